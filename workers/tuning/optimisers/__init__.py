"""The optimisers of a job, one generation at a time, each with an exact checkpoint of its state.

`base` writes down what every optimiser does (`Optimiser`: `step`, `best`, `front`, `evaluations`,
`state`, `restore`, what resume guarantees and what each raises); `ranking` is the one
feasibility-first ranking of candidates; `registry.make_optimiser` builds the spec's optimiser
from the module named as it is (`ga`, `de`, `cmaes`, `pso`, `nsga2`: each owns its construction and
its checkpoint; their options are the spec's models in `workers.spec.algorithms`, whose `REGISTRY`
is the one list of optimisers). `pymoo_driver` drives any pymoo algorithm by ask and tell.
"""
