"""The tuning of one job, in this process: from a spec to generations, a result and a front.

Owns the submission's checks against the plant (`validation.validate_spec`), the scenarios a job
simulates (`scenarios`), the per-individual metrics of a batched evaluation (`metrics.Figures`),
the pymoo problem over log10 of the gains (`problem`), the optimisers (`optimisers`, `cmaes`, the
checkpointed population `packed`), the generation loop with its checkpoints (`tuner.Tuner`) and
the re-simulation of given gains (`reevaluate`).

May import: `workers.spec`, `workers.errors`, `workers.versions`, `sim`, numpy, pymoo, cma. Not the
store, nor SQL: a job runs here the same whether a worker or a test drives it.
"""
