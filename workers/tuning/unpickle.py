"""Read a checkpoint's pickle, written by this code or by an earlier layout of `workers`.

A pickle names the module of each class and function it holds by its dotted path. Two of them
are this package's own (`_individual`, the compact `Individual` of a pymoo optimiser's state, and
`_Randn`, CMA-ES's generator), and stores hold checkpoints written when they lived elsewhere: at
`workers.optimisers` and `workers.cmaes` (before the rooms of `workers`), then at
`workers.tuning.optimisers` (a module then, a package now) and `workers.tuning.cmaes`. A job running
then resumes now, bit for bit, instead of starting afresh.
"""

from __future__ import annotations

import io
import pickle

__all__ = ["MOVED_MODULES", "loads"]

MOVED_MODULES = {
    "workers.optimisers": "workers.tuning.optimisers.pymoo_driver",
    "workers.cmaes": "workers.tuning.optimisers.cmaes",
    "workers.tuning.optimisers": "workers.tuning.optimisers.pymoo_driver",
    "workers.tuning.cmaes": "workers.tuning.optimisers.cmaes",
}
"""Module paths that checkpoints of earlier versions name -> where those modules' pickled names are now."""


class _Unpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        return super().find_class(MOVED_MODULES.get(module, module), name)


def loads(blob: bytes):
    """`pickle.loads(blob)`, with the modules of `MOVED_MODULES` looked up at their new place."""
    return _Unpickler(io.BytesIO(blob)).load()
