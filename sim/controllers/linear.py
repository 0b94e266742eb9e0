"""Each controller's law as a discrete linear state-space form, by exact differentiation of the law at the origin.

x(k+1) = A x(k) + B e(k), u(k) = C x(k) + D e(k) for k ≥ 1, over the six joints (at k = 0 the laws
that difference the error take e(-1) = e(0): the form holds from the first state the law leaves).
x stacks the law's states state by state, state r of joint j at row 6 r + j, in the order of the
controller's `states`; a law that reads the torque applied over the previous step (the incremental
FIC) has it as one more state, taken as its own command of the previous sample, which it is in
the loop's linear region (no clip, no lag, no delay). u is the command's part that depends on the
error: the tracks' values enter only through the matrices the law multiplies by (computed
torque's inertia M_q, which is the form's at one sample), never as offsets.

The law is run once on affine maps of (x, e, u_prev) instead of numbers, so A, B, C, D are its
exact derivatives, not finite differences. Its nonlinear operations are taken at the origin, where
a linearisation of the loop about the reference sits: `clip` is the identity there (0 is inside its
limits) and the fuzzy surface is its slope at E = DE = 0 (DU = E + DE for Table 5's rules, for
|E|, |DE| ≤ 1/3). A law that multiplies two values that both depend on (x, e) has no linear form;
that raises `ValueError`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from .. import fuzzy
from ..errors import InvalidParameter
from .base import JOINTS, Sample
from .batch import checked_form
from .registry import controller as declaration

__all__ = ["LinearForm", "linear_form"]


class LinearForm(NamedTuple):
    """x(k+1) = A x(k) + B e(k), u(k) = C x(k) + D e(k) over the six joints (see the module's docstring).

    A: (6 n, 6 n), B: (6 n, 6), C: (6, 6 n), D: (6, 6), n the number of `states` (their names, in
    the order of x's blocks of six rows); units: e [rad], u [N·m], x the states' own.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]

    def joint(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of joint j alone, (n, n), (n, 1), (1, n), (1, 1), for a law that acts on each joint
        alone; raises `ValueError` where the joints are coupled (computed torque's inertia, off its diagonal)."""
        rows = [JOINTS * r + j for r in range(len(self.states))]
        others = [i for i in range(self.A.shape[0]) if i not in rows]
        joints = [i for i in range(JOINTS) if i != j]
        coupled = (
            np.any(self.A[np.ix_(rows, others)])
            or np.any(self.A[np.ix_(others, rows)])
            or np.any(self.B[np.ix_(rows, joints)])
            or np.any(self.C[np.ix_(joints, rows)])
            or np.any(self.C[np.ix_([j], others)])
            or np.any(self.D[j, joints])
            or np.any(self.D[joints, j])
        )
        if coupled:
            raise ValueError(f"joint {j} is coupled to the others: take the six joints' form")
        return (
            self.A[np.ix_(rows, rows)],
            self.B[np.ix_(rows, [j])],
            self.C[np.ix_([j], rows)],
            self.D[np.ix_([j], [j])],
        )


class _Affine:
    """c + L v per joint: `coefficients` (6, V) over the variables v = (x, e, u_prev), `offset` (6,)."""

    __slots__ = ("coefficients", "offset")
    __array_ufunc__ = None  # so that `array * affine` is the affine's __rmul__, not an array of objects

    def __init__(self, coefficients: np.ndarray, offset: np.ndarray):
        self.coefficients, self.offset = coefficients, offset

    @property
    def constant(self) -> bool:
        return not np.any(self.coefficients)

    def _lift(self, other) -> _Affine:
        if isinstance(other, _Affine):
            return other
        offset = np.broadcast_to(np.asarray(other, dtype=float), (JOINTS,))
        return _Affine(np.zeros_like(self.coefficients), offset)

    def __add__(self, other):
        other = self._lift(other)
        return _Affine(self.coefficients + other.coefficients, self.offset + other.offset)

    __radd__ = __add__

    def __sub__(self, other):
        other = self._lift(other)
        return _Affine(self.coefficients - other.coefficients, self.offset - other.offset)

    def __rsub__(self, other):
        return self._lift(other) - self

    def __mul__(self, other):
        other = self._lift(other)
        if not self.constant and not other.constant:
            raise ValueError("the law multiplies two values that depend on the state or the error: it is not linear")
        factor, scaled = (other, self) if other.constant else (self, other)
        return _Affine(scaled.coefficients * factor.offset[:, None], scaled.offset * factor.offset)

    __rmul__ = __mul__

    def __truediv__(self, other):
        other = self._lift(other)
        if not other.constant:
            raise ValueError("the law divides by a value that depends on the state or the error: it is not linear")
        return _Affine(self.coefficients / other.offset[:, None], self.offset / other.offset)

    def __rtruediv__(self, other):
        return self._lift(other) / self


def _fuzzy_slopes() -> tuple[float, float]:
    """dDU/dE and dDU/dDE at E = DE = 0, the same on either side of it (else the origin is a kink)."""
    out = fuzzy.CENTRES[fuzzy.RULES]  # row DE, column E
    centre = len(fuzzy.CENTRES) // 2
    step = fuzzy.CENTRES[centre + 1] - fuzzy.CENTRES[centre]
    slopes = []
    for up, down in (
        ((centre, centre + 1), (centre, centre - 1)),  # along E
        ((centre + 1, centre), (centre - 1, centre)),  # along DE
    ):
        right, left = (out[up] - out[centre, centre]) / step, (out[centre, centre] - out[down]) / step
        if not np.isclose(right, left, rtol=1e-12, atol=0.0):
            raise ValueError("the fuzzy surface has a kink at the origin: it has no linear form there")
        slopes.append(float(right))
    return slopes[0], slopes[1]


class _Linearised(Sample):
    """A law's sample on affine maps of (x, e, u_prev): the gains and tracks are constants."""

    __slots__ = ()

    def first(self, at_start, later):
        return later  # the form holds for k ≥ 1

    def clip(self, value, limit):
        if isinstance(value, _Affine) and np.any(np.abs(value.offset) >= limit):
            raise ValueError("a clipped value is at its limit at the origin: the law has no linear form there")
        return value

    def fuzzy(self, E, DE):
        slope_E, slope_DE = _fuzzy_slopes()
        return slope_E * E + slope_DE * DE

    def times(self, matrix, vector):
        matrix = np.asarray(matrix, dtype=float)
        if not isinstance(vector, _Affine):
            return matrix @ vector
        return _Affine(matrix @ vector.coefficients, matrix @ vector.offset)

    def let(self, name, value):
        return value


def linear_form(
    controller: str,
    gains: Mapping[str, float | np.ndarray],
    sample_time: float,
    *,
    form: str = "",
    tracks: Mapping[str, np.ndarray] | None = None,
) -> LinearForm:
    """The discrete linear state-space form of `controller`'s law at sample time T_s [s] (module docstring).

    gains: name -> a value for all joints or (6,) per joint [SI]; form: one of its forms ("" the
    default); tracks: name -> the track's value at the sample of the form, (6, 6) for a matrix the
    law multiplies by (required: computed torque's `inertia`); a track per joint is an offset and
    may be left out. Raises `InvalidParameter` for an unknown controller, a gain or matrix missing.
    """
    definition = declaration(controller)
    form = checked_form(definition, form)
    tracks = dict(tracks or {})
    constants = {}
    for name in definition.gains:
        if name not in gains:
            raise InvalidParameter(f"gains.{name}", f"is missing; {controller} takes {', '.join(definition.gains)}")
        constants[name] = np.broadcast_to(np.asarray(gains[name], dtype=float), (JOINTS,)).copy()
    track_values = {}
    for name, track in definition.tracks.items():
        if name in tracks:
            track_values[name] = np.broadcast_to(np.asarray(tracks[name], dtype=float), track.shape)
        elif len(track.shape) == 1:
            track_values[name] = np.zeros(track.shape)
        else:
            raise InvalidParameter(f"tracks.{name}", f"is needed: the law multiplies by it ({track.meaning})")

    states = tuple(definition.states)
    n_x = JOINTS * len(states)
    variables = n_x + 2 * JOINTS  # x, then e, then u_prev

    def unit(first_row: int) -> _Affine:
        coefficients = np.zeros((JOINTS, variables))
        coefficients[np.arange(JOINTS), first_row + np.arange(JOINTS)] = 1.0
        return _Affine(coefficients, np.zeros(JOINTS))

    sample = _Linearised()
    sample.e, sample.u_prev, sample.dt = unit(n_x), unit(n_x + JOINTS), float(sample_time)
    sample.gains, sample.track, sample.form = constants, track_values, form
    sample.state = {name: unit(JOINTS * r) for r, name in enumerate(states)}
    command, new_state = definition.law(sample)
    command = sample.e._lift(command)
    rows = np.zeros((0, variables))  # a law without a state has an empty x
    rows = np.vstack([rows, *(sample.e._lift(new_state[name]).coefficients for name in states)])
    x, e, u_prev = slice(0, n_x), slice(n_x, n_x + JOINTS), slice(n_x + JOINTS, variables)
    A, B, C, D = rows[:, x], rows[:, e], command.coefficients[:, x], command.coefficients[:, e]
    if np.any(rows[:, u_prev]) or np.any(command.coefficients[:, u_prev]):
        # the torque applied last is the law's own last command: one more state, u_prev(k+1) = u(k)
        A = np.block([[A, rows[:, u_prev]], [C, command.coefficients[:, u_prev]]])
        B = np.vstack([B, D])
        C = np.hstack([C, command.coefficients[:, u_prev]])
        states = (*states, "u_prev")
    return LinearForm(A, B, C, D, states)
