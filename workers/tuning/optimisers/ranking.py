"""The one feasibility-first ranking of candidates: feasible ones first, by their objective; then
infeasible ones, by their constraint violation; ties keep their order.

This is the order of pymoo's single-objective survival, which the GA, DE and PSO apply themselves;
CMA-ES, which sees only ranks, is told this one, and keeps its best so far by it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["violation", "order", "positions", "precedes"]


def violation(G: np.ndarray | None, n: int) -> np.ndarray:
    """pymoo's constraint violation CV (n,) of constraint values G (n, C), g <= 0 met: Σ max(0, g)
    per candidate; zeros without constraints (G None)."""
    return np.zeros(n) if G is None else np.maximum(G, 0.0).sum(axis=1)


def _key(f, cv):
    """The ranking's key, first entry first: (infeasible, what it is ranked by among its kind)."""
    infeasible = cv > 0.0
    return infeasible, np.where(infeasible, cv, f)


def order(f: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Indices (N,) of candidates with objectives f (N,) and violations cv (N,), best first."""
    infeasible, value = _key(f, cv)
    return np.lexsort((np.arange(len(cv)), value, infeasible))


def positions(f: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Each candidate's place (N,) in `order` as floats, 0.0 the best: the f-values CMA-ES is told."""
    ranked = np.empty(len(cv))
    ranked[order(f, cv)] = np.arange(len(cv))
    return ranked


def precedes(f_a: float, cv_a: float, f_b: float, cv_b: float) -> bool:
    """Whether candidate a ranks strictly before b (a tie keeps b, the one held already)."""
    infeasible_a, value_a = _key(f_a, cv_a)
    infeasible_b, value_b = _key(f_b, cv_b)
    return (bool(infeasible_a), float(value_a)) < (bool(infeasible_b), float(value_b))
