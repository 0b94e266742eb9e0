"""The pymoo problem of a tuning job: decision variables are log10 gains; objectives and constraints
are those of the spec (`workers.tuning.metrics`): J (Eq. 12), J + w·E, or (J, E), over its scenarios.

A `GainLayout` maps the decision vector x (n_var,) to per-joint SI gains (G, 6), G the number of
gains of the controller. Variables are gain-major: all slots of the first gain, then the next.
The layouts (`workers.spec.jobspec.JOINT_SLOTS`):
- shared: 1 slot per gain, the same value on all six joints;
- paper: 3 slots a, b, c on joints [a, b, c, c, b, a] (Table 4's pattern);
- per_joint: 6 slots, one per joint.
`TuningProblem` evaluates a whole population on all its scenarios with one batched
`evaluate_scenarios` call, or with `fold` one `evaluate_groups` call that also runs other gains on
other scenarios (the tuner's validation of its best on the validation seeds) beside the population.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from pymoo.core.problem import Problem

import sim

from ..spec.jobspec import JOINT_SLOTS, JobSpec
from .metrics import Computed, Figures
from .optimisers import ranking

__all__ = ["JOINT_SLOTS", "GainLayout", "TuningProblem"]

AT_BOUND_SHARE = 0.01
"""A variable within this share of its box width of a bound is reported in `at_bound`."""


@dataclasses.dataclass(frozen=True)
class GainLayout:
    """How the decision vector maps to gains. names: the gains (G,); lower, upper: (n_var,) log10 bounds."""

    layout: str
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def from_spec(cls, spec: JobSpec) -> GainLayout:
        slots = cls.slots(spec.layout)
        bounds = np.array([spec.bounds[name] for name in spec.gain_names], dtype=float)  # (G, 2)
        lower = np.repeat(bounds[:, 0], slots)
        upper = np.repeat(bounds[:, 1], slots)
        lower.flags.writeable = upper.flags.writeable = False
        return cls(spec.layout, spec.gain_names, lower, upper)

    @staticmethod
    def slots(layout: str) -> int:
        """Variables per gain: 1, 3 or 6."""
        return max(JOINT_SLOTS[layout]) + 1

    @property
    def n_var(self) -> int:
        return len(self.names) * self.slots(self.layout)

    @property
    def variable_names(self) -> list[str]:
        """One name per variable: `K_P` (shared), `K_P[1,6]` (paper, the joints it sets), `K_P[3]` (per joint)."""
        joints = JOINT_SLOTS[self.layout]
        out = []
        for name in self.names:
            for slot in range(self.slots(self.layout)):
                if self.layout == "shared":
                    out.append(name)
                else:
                    members = ",".join(str(j + 1) for j, s in enumerate(joints) if s == slot)
                    out.append(f"{name}[{members}]")
        return out

    def gains(self, X: np.ndarray) -> np.ndarray:
        """Per-joint SI gains (N, G, 6) of decision vectors X (N, n_var) [log10 SI]."""
        X = np.asarray(X, dtype=float)
        per_var = np.power(10.0, X).reshape(X.shape[0], len(self.names), self.slots(self.layout))
        return per_var[:, :, list(JOINT_SLOTS[self.layout])]

    def as_dict(self, gains: np.ndarray) -> dict[str, np.ndarray]:
        """{name: (N, 6)} of gains (N, G, 6), the form `sim.evaluate` takes."""
        return {name: gains[:, i, :] for i, name in enumerate(self.names)}

    def at_bound(self, x: np.ndarray) -> list[str]:
        """Names of the variables of x (n_var,) within AT_BOUND_SHARE of the box width of a bound."""
        margin = AT_BOUND_SHARE * (self.upper - self.lower)
        near = (np.asarray(x) - self.lower <= margin) | (self.upper - np.asarray(x) <= margin)
        return [name for name, flag in zip(self.variable_names, near, strict=True) if flag]


class TuningProblem(Problem):
    """Minimise the spec's objective over log10 gains in their box, subject to its constraints; the
    population is evaluated on every scenario in one batched call.

    Besides F (N, n_obj) and G (N, C) when there are constraints, `_evaluate` returns `figures`
    (N, width), the per-individual figures of `workers.tuning.metrics.Figures`, which pymoo stores on the
    individuals: they are checkpointed with the population and never recomputed, so a reported
    cost is the simulated one, bit for bit.
    """

    def __init__(self, layout: GainLayout, figures: Figures, scenarios: Sequence[sim.Scenario]):
        super().__init__(
            n_var=layout.n_var,
            n_obj=figures.n_obj,
            n_ieq_constr=len(figures.limits),
            xl=layout.lower.copy(),
            xu=layout.upper.copy(),
            elementwise=False,
        )
        self.layout = layout
        self.figures = figures
        self.scenarios = tuple(scenarios)
        self._fold: tuple[tuple[sim.Scenario, ...], dict[str, np.ndarray]] | None = None
        self._folded: tuple[sim.Result, ...] | None = None

    def fold(self, scenarios: Sequence[sim.Scenario], gains: np.ndarray) -> None:
        """Run `gains` (M, G, 6) [SI] on `scenarios` in the engine call of the next `simulate`, whose
        results `take_folded` gives."""
        self._fold, self._folded = (tuple(scenarios), self.layout.as_dict(gains)), None

    def take_folded(self) -> tuple[sim.Result, ...] | None:
        """The folded gains' results (one `sim.Result` per scenario of `fold`), or None if no
        `simulate` ran since `fold` (the optimiser had nothing to simulate); either way the fold
        is over."""
        folded, self._fold, self._folded = self._folded, None, None
        return folded

    def simulate(self, X: np.ndarray, *, spare_infeasible: bool = False) -> Computed:
        """F, G and the figure vectors of decision vectors X (N, n_var) [log10 SI].

        With `spare_infeasible` (a feasibility-first optimiser, which reads an infeasible individual's
        objective only to break a tie of violations) and margin constraints alone, the individuals
        their bound proves infeasible are not simulated (`Figures.screen`), but for the least
        infeasible one: until the individual of least violation (the first of equals) is a simulated
        one, that one is simulated too (a simulated loop that diverges has a larger violation than its
        bound's), so that an optimiser's best always has simulated figures."""
        gains = self.layout.gains(X)
        alpha = simulated = None
        if spare_infeasible and self.figures.screens:
            alpha, simulated = self.figures.screen(gains)
        population = self.layout.as_dict(gains if simulated is None else gains[simulated])
        if self._fold is None:
            results = sim.evaluate_scenarios(self.scenarios, population)
        else:  # the population's lanes and the folded ones in one call; each lane's bits as alone
            results, self._folded = sim.evaluate_groups([(self.scenarios, population), self._fold])
            self._fold = None
        computed = self.figures.compute(gains, results, simulated=simulated, alpha=alpha)
        while simulated is not None:
            least = int(np.argmin(ranking.violation(computed.G, len(X))))
            if simulated[least]:
                break
            more = sim.evaluate_scenarios(self.scenarios, self.layout.as_dict(gains[least : least + 1]))
            rows = np.append(np.flatnonzero(simulated), least)
            results = _joined(results, more, np.argsort(rows, kind="stable"))
            simulated[least] = True
            computed = self.figures.compute(gains, results, simulated=simulated, alpha=alpha)
        return computed

    def _evaluate(self, X, out, *args, **kwargs):
        computed = self.simulate(X)
        out["F"] = computed.F
        if computed.G is not None:
            out["G"] = computed.G
        out["figures"] = computed.vectors


def _joined(first: Sequence[sim.Result], more: Sequence[sim.Result], order: np.ndarray) -> tuple[sim.Result, ...]:
    """Per scenario, the individuals of `first` and then of `more` as one `sim.Result` (its arrays, the
    per-individual fields; no series), rows taken in `order` (indices into that concatenation): what
    one call of them all would have given, since an individual's figures do not depend on the others'."""
    return tuple(
        dataclasses.replace(a, **{name: np.concatenate([values, getattr(b, name)])[order] for name, values in _rows(a)})
        for a, b in zip(first, more, strict=True)
    )


def _rows(result: sim.Result):
    """(name, (N, …) values) of `result`'s per-individual fields: those that are arrays."""
    for field in dataclasses.fields(result):
        values = getattr(result, field.name)
        if isinstance(values, np.ndarray):
            yield field.name, values
