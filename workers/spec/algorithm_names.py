# GENERATED FILE - do not edit. Written by `python -m workers.spec.algorithms` from
# workers.spec.algorithms.REGISTRY (a test checks they agree).
"""The optimisers' names in the registry's order, without pydantic (the command line's help)."""

ALGORITHMS = ("ga", "de", "cmaes", "pso", "nsga2")
