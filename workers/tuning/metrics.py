"""The per-individual figures of a job: aggregated over its scenarios, packed in one float64 vector.

`aggregate` turns per-scenario values (N, S) into one per individual (mean, max, or CVaR: the
mean of the worst α share). `Figures.compute` makes, from the per-scenario `sim.Result`s of a
batch, every figure a history row, a result and a front point report, and the objective and
constraint values the optimiser sees (docs/model.md, "Tuning goals"):

- J = the aggregate of the scenarios' costs (Eq. 12), E = the aggregate of their efforts, e_MS the
  aggregate of theirs; the torque figures and the saturated share are the worst scenario's;
- the objective: J (eq12), J + w·E (weighted), or (J, E) (pareto); for a diverged individual E is
  replaced by 2 (τ_max/τ_ref)², above any stable run's (1e12 where τ_max is infinite);
- a constraint g = (value − limit)/scale ≤ 0 (scale: the limit for torques, 1 for the share), and
  at least 1 for a diverged individual; the reported violation is max(0, value − limit) in the
  constraint's unit. A margin constraint is a lower limit: g = (limit − value)/limit (at least
  -1), its value the disk gain or phase margin of `workers.tuning.margin_bound`'s bound of the
  individual's disk margin, and its violation max(0, limit − value).

pymoo keeps one Python object per individual and copies every attribute in and out of it one by
one; one vector instead of a dozen attributes keeps that bookkeeping small beside the simulation.
The vectors are checkpointed with the population and never recomputed, so a reported figure is
the simulated one, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import sim

from ..spec.jobspec import JobSpec
from ..spec.names import MARGIN_CONSTRAINTS
from .margin_bound import MarginBound, margin_values

__all__ = ["aggregate", "Figures", "Computed"]


def aggregate(values: np.ndarray, how: str, alpha: float | None = None) -> np.ndarray:
    """One value per row of `values` (N, S): the mean, the max, or CVaR_α, the mean of the worst α
    share, (1/(αS)) (Σ_{i<m} x_(i) + (αS − m) x_(m)), x sorted worst first, m = ⌊αS⌋. A row's value
    does not depend on the other rows. One scenario: its values as they are."""
    values = np.asarray(values, dtype=float)
    if values.shape[1] == 1:
        return values[:, 0].copy()
    if how == "mean":
        return values.mean(axis=1)
    if how == "max":
        return values.max(axis=1)
    if how != "cvar" or alpha is None:
        raise ValueError(f"unknown aggregate {how!r} (alpha {alpha})")
    n = values.shape[1]
    share = alpha * n
    whole = min(int(math.floor(share)), n)
    worst = -np.sort(-values, axis=1)  # (N, S), the worst first; inf stays inf
    weights = np.zeros(n)
    weights[:whole] = 1.0
    if whole < n:
        weights[whole] = share - whole
    used = weights > 0.0  # 0 · inf would be NaN: leave the scenarios with no weight out
    return (worst[:, used] * weights[used]).sum(axis=1) / share


class Computed:
    """What `Figures.compute` returns for a batch: F (N, n_obj), G (N, C) or None, and the packed
    figure vectors (N, width)."""

    def __init__(self, F: np.ndarray, G: np.ndarray | None, vectors: np.ndarray):
        self.F, self.G, self.vectors = F, G, vectors


class Figures:
    """The layout of an individual's figure vector (width G·6 + 18 + S + C, and 1 more with a margin
    constraint): gains (G, 6) [SI], exactly the values simulated; diverged (1.0 or 0.0, any
    scenario); e_ms [deg², inf if diverged]; cost J [SI]; effort E [1, inf if diverged, NaN if τ_ref
    undefined]; saturation [share]; objective_value; torque_peak (6,) and torque_rms (6,) [N·m], the
    worst scenario's; scenario_costs (S,) [SI]; violations (C,) of the constraints set, in their
    units; with a margin constraint, the bound of the disk margin α [1] (`MarginBound`).
    """

    def __init__(self, spec: JobSpec, scenarios: Sequence[sim.Scenario]):
        self.n_gains = len(spec.gain_names)
        self.n_scenarios = len(scenarios)
        self.objective = spec.objective
        self.robust = spec.robust
        self.limits = spec.constraints.limits
        self.constraint_names = tuple(self.limits)
        caps = [(s.robot.tau_max / s.torque_reference) ** 2 for s in scenarios]
        self._effort_penalty = 2.0 * max(caps) if all(math.isfinite(c) for c in caps) else 1e12
        g = 6 * self.n_gains
        self._gains = slice(0, g)
        self._diverged, self._e_ms, self._cost, self._effort, self._saturation, self._objective = range(g, g + 6)
        self._peak, self._rms = slice(g + 6, g + 12), slice(g + 12, g + 18)
        self._scenario_costs = slice(g + 18, g + 18 + self.n_scenarios)
        self._violations = slice(self._scenario_costs.stop, self._scenario_costs.stop + len(self.limits))
        self.width = self._violations.stop
        self.margin_bound = None
        if any(name in self.limits for name in MARGIN_CONSTRAINTS):
            self.margin_bound = MarginBound(spec, scenarios)
            self._bound = self.width
            self.width += 1

    @property
    def n_obj(self) -> int:
        return self.objective.n_objectives

    def _aggregate(self, values: np.ndarray) -> np.ndarray:
        return aggregate(values, self.robust.aggregate, self.robust.cvar_alpha)

    @property
    def screens(self) -> bool:
        """Whether the margin bound may spare the simulation of the individuals it proves infeasible
        (`screen`): every constraint is a margin constraint, whose violation needs no simulation."""
        return self.margin_bound is not None and all(name in MARGIN_CONSTRAINTS for name in self.limits)

    def screen(self, gains: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(α (N,), the margin bound of each of gains (N, G, 6) [SI]; simulate (N,) bool): the
        individuals to simulate, those whose bound meets every margin limit, and of the others the one
        of least violation (the first of equals), so that the least infeasible individual of any
        population of a feasibility-first optimiser has simulated figures. Needs `screens`."""
        alpha = self.margin_bound.alpha(gains)
        values = margin_values(alpha)
        violation = sum(np.maximum(_margin_g(values[name], limit), 0.0) for name, limit in self.limits.items())
        simulate = violation <= 0.0
        if not simulate.all():
            spared = np.flatnonzero(~simulate)
            simulate[spared[np.argmin(violation[spared])]] = True
        return alpha, simulate

    def compute(
        self,
        gains: np.ndarray,
        results: Sequence[sim.Result],
        *,
        simulated: np.ndarray | None = None,
        alpha: np.ndarray | None = None,
    ) -> Computed:
        """F, G and the figure vectors of gains (N, G, 6) from the batch's per-scenario results: of
        every individual, or (`simulated` (N,) bool, with their margin bound `alpha` (N,) from
        `screen`) of those simulated alone. An individual not simulated has NaN figures (its cost
        NaN: `simulated`), no divergence, objectives +inf, and its margin constraints' values from
        the bound alone."""
        n = gains.shape[0]
        ran = np.ones(n, dtype=bool) if simulated is None else np.asarray(simulated, dtype=bool)

        def scattered(values: np.ndarray, fill=np.nan) -> np.ndarray:
            """(N, …) of the simulated individuals' (M, …) `values`, `fill` for the others."""
            out = np.full((n, *values.shape[1:]), fill, dtype=values.dtype)
            out[ran] = values
            return out

        def stacked(name: str) -> np.ndarray:
            """(M, S, …) a field of the results, per simulated individual and scenario."""
            return np.stack([getattr(r, name) for r in results], axis=1)

        simulated_costs = stacked("cost")
        costs = scattered(simulated_costs)  # (N, S)
        diverged = scattered(np.any(stacked("diverged"), axis=1), fill=False)
        with np.errstate(invalid="ignore"):  # NaN efforts (τ_ref undefined) stay NaN
            effort = scattered(self._aggregate(stacked("effort")))
        cost = scattered(self._aggregate(simulated_costs))
        out = np.empty((n, self.width))
        out[:, self._gains] = gains.reshape(n, -1)
        out[:, self._diverged] = diverged
        out[:, self._e_ms] = scattered(self._aggregate(stacked("e_ms")))
        out[:, self._cost] = cost
        out[:, self._effort] = effort
        out[:, self._saturation] = scattered(np.max(stacked("saturation"), axis=1))
        out[:, self._peak] = scattered(np.max(stacked("torque_peak"), axis=1))
        out[:, self._rms] = scattered(np.max(stacked("torque_rms"), axis=1))
        out[:, self._scenario_costs] = costs
        effort_objective = np.where(diverged, self._effort_penalty, effort)
        if self.objective.kind == "weighted":
            objective = cost + self.objective.torque_weight * effort_objective
        else:
            objective = cost
        out[:, self._objective] = objective
        F = np.stack([cost, effort_objective], axis=1) if self.n_obj == 2 else objective[:, None]
        F = np.where(ran[:, None], F, np.inf)  # ranked after every simulated one of the same violation
        G = None
        if self.limits:
            values = {
                "torque_peak_max": out[:, self._peak].max(axis=1),
                "torque_rms_max": out[:, self._rms].max(axis=1),
                "saturation_max": out[:, self._saturation],
            }
            if self.margin_bound is not None:
                out[:, self._bound] = alpha = self.margin_bound.alpha(gains) if alpha is None else alpha
                values.update(margin_values(alpha))
            amounts, G = [], []
            for name, limit in self.limits.items():
                if name in MARGIN_CONSTRAINTS:
                    amounts.append(np.maximum(limit - values[name], 0.0))
                    g = _margin_g(values[name], limit)
                else:
                    excess = values[name] - limit
                    amounts.append(np.maximum(np.nan_to_num(excess, nan=np.inf), 0.0))
                    g = np.nan_to_num(excess / (1.0 if name == "saturation_max" else limit), nan=1.0, posinf=1.0)
                G.append(np.where(diverged, np.maximum(g, 1.0), g))
            out[:, self._violations] = np.stack(amounts, axis=1)
            G = np.stack(G, axis=1)
        return Computed(F, G, out)

    # ------------------------------------------------------------------ reading one vector
    def gains(self, vector: np.ndarray) -> np.ndarray:
        """(G, 6) [SI]"""
        return vector[self._gains].reshape(self.n_gains, 6)

    def diverged(self, vectors: np.ndarray) -> np.ndarray:
        """bool of (…, width) vectors"""
        return vectors[..., self._diverged] != 0.0

    def cost(self, vectors: np.ndarray) -> np.ndarray:
        """J of (…, width) vectors"""
        return vectors[..., self._cost]

    def simulated(self, vectors: np.ndarray) -> np.ndarray:
        """bool of (…, width) vectors: whether the individual was simulated (`screen`: a GA with margin
        constraints alone spares those the bound proves infeasible; their cost is NaN)."""
        return ~np.isnan(vectors[..., self._cost])

    def effort(self, vectors: np.ndarray) -> np.ndarray:
        return vectors[..., self._effort]

    def e_ms(self, vector: np.ndarray) -> float:
        return float(vector[self._e_ms])

    def saturation(self, vector: np.ndarray) -> float:
        return float(vector[self._saturation])

    def objective_value(self, vector: np.ndarray) -> float:
        return float(vector[self._objective])

    def torque_peak(self, vector: np.ndarray) -> np.ndarray:
        return vector[self._peak]

    def torque_rms(self, vector: np.ndarray) -> np.ndarray:
        return vector[self._rms]

    def scenario_costs(self, vector: np.ndarray) -> np.ndarray:
        return vector[self._scenario_costs]

    def margin_bound_alpha(self, vector: np.ndarray) -> float | None:
        """The bound of the disk margin α [1] the margin constraints were checked on (None without one)."""
        return None if self.margin_bound is None else float(vector[self._bound])

    def violations(self, vector: np.ndarray) -> dict[str, float]:
        """name -> max(0, value − limit) in the constraint's unit, in the order of CONSTRAINTS."""
        return dict(zip(self.constraint_names, (float(v) for v in vector[self._violations]), strict=True))

    def reported(self, vector: np.ndarray) -> dict:
        """The simulated figures of one individual as a result reports them (JSON-able, null for a
        non-finite value): cost, e_ms, diverged, effort, saturation, objective_value, feasible,
        constraint_violation, scenario_costs, torque_peak, torque_rms."""
        return {
            "cost": float(self.cost(vector)),
            "e_ms": _finite(self.e_ms(vector)),
            "diverged": bool(self.diverged(vector)),
            "effort": _finite(self.effort(vector)),
            "saturation": _finite(self.saturation(vector)),
            "objective_value": self.objective_value(vector),
            "feasible": self.feasible(vector),
            "constraint_violation": {name: _finite(v) for name, v in self.violations(vector).items()},
            "scenario_costs": [float(v) for v in self.scenario_costs(vector)],
            "torque_peak": [float(v) for v in self.torque_peak(vector)],
            "torque_rms": [float(v) for v in self.torque_rms(vector)],
        }

    def feasible(self, vector: np.ndarray) -> bool:
        """No constraint, or every one met by a stable run."""
        if not self.limits:
            return True
        return not self.diverged(vector) and all(v == 0.0 for v in vector[self._violations])


def _margin_g(value: np.ndarray, limit: float) -> np.ndarray:
    """A margin constraint's g (N,) of its values (N,) against its lower limit: (limit − value)/limit,
    at least -1 (module docstring)."""
    return np.maximum((limit - value) / limit, -1.0)


def _finite(value) -> float | None:
    return float(value) if np.isfinite(value) else None
