"""The pymoo problem of a tuning job: decision variables are log10 gains, the objective is J (Eq. 12).

A `GainLayout` maps the decision vector x (n_var,) to per-joint SI gains (G, 6), G the number of
gains of the controller. Variables are gain-major: all slots of the first gain, then the next.
The layouts (`workers.spec.JOINT_SLOTS`):
- shared: 1 slot per gain, the same value on all six joints;
- paper: 3 slots a, b, c on joints [a, b, c, c, b, a] (Table 4's pattern);
- per_joint: 6 slots, one per joint.
`TuningProblem` evaluates a whole population with one batched `sim.evaluate` call.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pymoo.core.problem import Problem

import sim

from .spec import JOINT_SLOTS, JobSpec

__all__ = ["JOINT_SLOTS", "GainLayout", "Figures", "TuningProblem"]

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


class Figures:
    """The per-individual figures a history row and a result report, packed in one float64 vector.

    pymoo keeps one Python object per individual and copies every attribute in and out of it one
    by one; one vector instead of five attributes keeps that bookkeeping small beside the
    simulation. Layout of a vector (width G·6 + 14): gains (G, 6) [SI], exactly the values
    simulated; diverged (1.0 or 0.0); e_ms [deg², inf if diverged]; torque_peak (6,) and
    torque_rms (6,) [N·m].
    """

    def __init__(self, n_gains: int):
        g = 6 * n_gains
        self.n_gains = n_gains
        self.width = g + 14
        self._gains = slice(0, g)
        self._diverged, self._e_ms = g, g + 1
        self._peak, self._rms = slice(g + 2, g + 8), slice(g + 8, g + 14)

    def pack(self, gains: np.ndarray, result: sim.Result) -> np.ndarray:
        """(N, width) from gains (N, G, 6) and the batch's `sim.Result`."""
        out = np.empty((gains.shape[0], self.width))
        out[:, self._gains] = gains.reshape(gains.shape[0], -1)
        out[:, self._diverged] = result.diverged
        out[:, self._e_ms] = result.e_ms
        out[:, self._peak] = result.torque_peak
        out[:, self._rms] = result.torque_rms
        return out

    def gains(self, vector: np.ndarray) -> np.ndarray:
        """(G, 6) [SI]"""
        return vector[self._gains].reshape(self.n_gains, 6)

    def diverged(self, vectors: np.ndarray) -> np.ndarray:
        """bool of (…, width) vectors"""
        return vectors[..., self._diverged] != 0.0

    def e_ms(self, vector: np.ndarray) -> float:
        return float(vector[self._e_ms])

    def torque_peak(self, vector: np.ndarray) -> np.ndarray:
        return vector[self._peak]

    def torque_rms(self, vector: np.ndarray) -> np.ndarray:
        return vector[self._rms]


class TuningProblem(Problem):
    """Minimise J over log10 gains in their box; the population is evaluated in one batched call.

    Besides F (N, 1), `_evaluate` returns `figures` (N, width), the per-individual figures of
    `Figures`, which pymoo stores on the individuals: they are checkpointed with the population
    and never recomputed, so a reported cost is the simulated one, bit for bit.
    """

    def __init__(self, layout: GainLayout, scenario: sim.Scenario):
        super().__init__(n_var=layout.n_var, n_obj=1, xl=layout.lower.copy(), xu=layout.upper.copy(), elementwise=False)
        self.layout = layout
        self.scenario = scenario
        self.figures = Figures(len(layout.names))

    def _evaluate(self, X, out, *args, **kwargs):
        gains = self.layout.gains(X)
        result = sim.evaluate(self.scenario, self.layout.as_dict(gains))
        out["F"] = result.cost[:, None]
        out["figures"] = self.figures.pack(gains, result)
