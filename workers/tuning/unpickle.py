"""Read a checkpoint's pickle, written by this code or by an earlier layout of `workers`.

A pickle names the module of each class and function it holds by its dotted path. Two of them
are this package's own (the compact `Individual` of the optimisers' state, CMA-ES's generator),
and stores hold checkpoints written when they lived at `workers.optimisers` and `workers.cmaes`:
a job running then resumes now, bit for bit, instead of starting afresh.
"""

from __future__ import annotations

import io
import pickle

__all__ = ["MOVED_MODULES", "loads"]

MOVED_MODULES = {
    "workers.optimisers": "workers.tuning.optimisers",
    "workers.cmaes": "workers.tuning.cmaes",
}
"""Module paths that checkpoints of earlier versions name -> where those modules are now."""


class _Unpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        return super().find_class(MOVED_MODULES.get(module, module), name)


def loads(blob: bytes):
    """`pickle.loads(blob)`, with the modules of `MOVED_MODULES` looked up at their new place."""
    return _Unpickler(io.BytesIO(blob)).load()
