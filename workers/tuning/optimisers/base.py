"""What an optimiser is: the contract the `Tuner` relies on, written down once.

An optimiser searches the decision vectors x (n_var,) of its `TuningProblem` (log10 of the gains,
in the problem's box) one generation at a time, and owns everything its next generations depend
on, its random generators included.

Resume: `restore(state)` on an optimiser built afresh, from the same spec and problem, with the
`state()` of another after k generations, gives an optimiser whose next `step()`s, `best()`,
`front()` and `evaluations` are bit for bit those of the original's: the same individuals
simulated in the same order, the same generators' draws. A state is plain Python data, numpy
arrays and pickled pymoo or cma objects (`workers.tuning.tuner` pickles it into a checkpoint), read
back only by the same software versions that wrote it.
"""

from __future__ import annotations

import abc
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from ...errors import IncompatibleCheckpoint

__all__ = ["Front", "Optimiser", "require", "not_started"]


class Front(NamedTuple):
    """A multi-objective optimiser's non-dominated set: vectors (M, width), the figure vectors of
    `workers.tuning.metrics.Figures`; objectives (M, n_obj), what the optimiser minimised; feasible:
    whether its points meet the constraints (if none does, the set is the least infeasible one)."""

    vectors: np.ndarray
    objectives: np.ndarray
    feasible: bool


class Optimiser(abc.ABC):
    """One job's search, a generation per `step()`; see the module docstring for what resume guarantees.

    Errors: `step()` lets the problem's errors through (a simulation that cannot run); `best()`
    and a multi-objective one's `front()` raise RuntimeError before the first `step()`;
    `restore(state)` raises IncompatibleCheckpoint for a state it cannot continue from (another
    optimiser's, or one without what it needs).
    """

    @abc.abstractmethod
    def step(self) -> np.ndarray | None:
        """Run one generation (the first is the initial population): ask for candidates, evaluate
        them through the problem, tell the results. Returns the figure vectors (n, width) of the
        individuals it simulated, in the order simulated, or None when it had none to simulate."""

    @abc.abstractmethod
    def best(self) -> tuple[np.ndarray, np.ndarray]:
        """(figure vector (width,), decision vector (n_var,)) of the individual it ranks first so
        far: feasible before infeasible, then by violation, then by its objective (`ranking`); a
        multi-objective one's: the point of its front of lowest J."""

    def front(self) -> Front | None:
        """The non-dominated set so far of a multi-objective optimiser; None for a single-objective one."""
        return None

    @property
    @abc.abstractmethod
    def evaluations(self) -> int:
        """Individuals simulated so far, over all generations (and over the attempts before a restore)."""

    @abc.abstractmethod
    def state(self) -> dict:
        """Everything the next generations depend on, for `restore` (module docstring)."""

    @abc.abstractmethod
    def restore(self, state: dict) -> None:
        """Continue from `state()` of an optimiser of the same spec, bit for bit."""


def require(state: object, keys: Iterable[str], *, optimiser: str) -> dict:
    """`state` if it is a dict holding every one of `keys`; else IncompatibleCheckpoint naming `optimiser`."""
    missing = [key for key in keys if not isinstance(state, dict) or key not in state]
    if missing:
        raise IncompatibleCheckpoint(f"the checkpoint holds no {optimiser} state (it lacks {', '.join(missing)})")
    return state


def not_started(optimiser: Optimiser) -> RuntimeError:
    """The error of `best()` asked before the first generation."""
    return RuntimeError(f"{type(optimiser).__name__} has no best before its first generation")
