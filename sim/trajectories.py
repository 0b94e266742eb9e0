"""Reference trajectories X_ref(t) with exact first and second derivatives, sampled at the control rate.

The kinds of `sim.names.TRAJECTORIES` (docs/model.md, "Trajectories"). Every
parameter has a default, in SI units (angles in rad); `make_trajectory` resolves and validates
them and samples the path at t_k = k T_s, k = 0 … K-1, K = duration / T_s (the end time itself is
not a sample). Position, velocity and acceleration are exact at every sample: analytic for the
first three kinds, from the filter state for `random`, the spline's own derivatives for
`waypoints` (a clamped quintic spline through the user's rows; `Trajectory.from_waypoints`).

Shapes: t (K,) [s]; X (K, 6) pose [m, m, m, rad, rad, rad]; Xd (K, 6) rates [m/s, rad/s];
Xdd (K, 6) accelerations [m/s², rad/s²].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from . import waypoints
from ._checks import WHOLE_SAMPLES_RTOL, checked_sample_time, number, positive, whole_samples
from .errors import InvalidParameter, OutOfReach
from .kinematics import inverse_kinematics, leg_geometry
from .names import PATH_KINDS, PATH_LENGTH, TRAJECTORIES
from .robot import Robot
from .waypoints import waypoint_spline

__all__ = ["Trajectory", "TRAJECTORIES", "make_trajectory", "waypoint_spline"]


def _readonly(array, shape, name) -> np.ndarray:
    out = np.array(array, dtype=float)  # always a copy, so freezing it never touches the caller's array
    if out.shape != shape:
        raise ValueError(f"Trajectory.{name} must have shape {shape}, got {out.shape}")
    out.flags.writeable = False
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled reference path.

    `name`: the kind; `params`: its resolved parameters (plain floats, ints and lists), so that
    `make_trajectory(name, sample_time=sample_time, **params)` rebuilds the full path;
    `sample_time` T_s [s]; `t`: (K,) sample times k T_s [s]; `X`: (K, 6) pose
    [m, m, m, rad, rad, rad]; `Xd`: (K, 6) rates [m/s, rad/s]; `Xdd`: (K, 6) accelerations
    [m/s², rad/s²]. The arrays are read-only. A `head` keeps the `params` of the path it was cut
    from, so `duration` may be shorter than `params["duration"]`.
    """

    name: str
    params: dict
    sample_time: float
    t: np.ndarray = dataclasses.field(repr=False)
    X: np.ndarray = dataclasses.field(repr=False)
    Xd: np.ndarray = dataclasses.field(repr=False)
    Xdd: np.ndarray = dataclasses.field(repr=False)

    def __post_init__(self):
        K = np.shape(self.t)[0] if np.ndim(self.t) == 1 else -1
        if K < 1:
            raise ValueError(f"Trajectory.t must have shape (K,) with K >= 1, got {np.shape(self.t)}")
        object.__setattr__(self, "sample_time", float(self.sample_time))
        object.__setattr__(self, "params", dict(self.params))
        object.__setattr__(self, "t", _readonly(self.t, (K,), "t"))
        for name in ("X", "Xd", "Xdd"):
            object.__setattr__(self, name, _readonly(getattr(self, name), (K, 6), name))

    @classmethod
    def from_waypoints(cls, waypoints, *, sample_time: float = 1e-3, duration: float | None = None) -> Trajectory:
        """The `waypoints` path: `make_trajectory("waypoints", waypoints=…, duration=…, sample_time=…)`.

        `waypoints`: (n, 7) rows [t, x, y, z, roll, pitch, yaw] [s, m, m, m, rad, rad, rad], 2 ≤ n ≤
        `sim.names.MAX_WAYPOINTS`, times strictly increasing from 0, the last a whole number of
        samples (the path's duration); `duration` [s]: a shorter head of it (None: the last time).
        """
        return make_trajectory("waypoints", sample_time=sample_time, waypoints=waypoints, duration=duration)

    @property
    def duration(self) -> float:
        """K T_s [s]: the span the samples cover (the end time is not a sample)."""
        return self.t.shape[0] * self.sample_time

    def check_reach(self, robot: Robot) -> None:
        """Raise `OutOfReach` naming the legs and the time of the first sample out of reach; for a
        `waypoints` path, first naming the first of its waypoints (up to its duration) out of reach.

        A non-finite pose counts as out of reach, so a path never yields NaN joint angles.
        """
        if self.name == "waypoints":
            rows = np.array(self.params["waypoints"], dtype=float)
            rows = rows[rows[:, 0] <= self.duration * (1.0 + WHOLE_SAMPLES_RTOL)]
            k, legs = _first_out_of_reach(robot, rows[:, 1:])
            if k is not None:
                raise OutOfReach(legs, index=k, time=float(rows[k, 0]), waypoint=k + 1)
        k, legs = _first_out_of_reach(robot, self.X)
        if k is not None:
            raise OutOfReach(legs, index=k, time=float(self.t[k]))

    def psi(self, robot: Robot) -> np.ndarray:
        """Joint angles along the path by Eq. 2, (K, 6) [rad], continuous in time (unwrapped from ψ(0) in (-π, π]).

        Raises `OutOfReach` with the time of the first unreachable sample.
        """
        self.check_reach(robot)
        return np.unwrap(inverse_kinematics(robot, self.X), axis=0)

    def head(self, duration: float) -> Trajectory:
        """The first K' = duration / T_s samples: the same path, only shorter (never sped up).

        `duration` [s] must be positive, at most `self.duration` and a whole number of samples.
        """
        field = "duration"
        duration = number(duration, field)
        if not duration > 0.0:
            raise InvalidParameter(field, f"must be positive, got {duration!r}")
        if duration > self.duration * (1.0 + WHOLE_SAMPLES_RTOL):
            raise InvalidParameter(field, f"{duration!r} s exceeds the path's duration {self.duration!r} s")
        K = whole_samples(duration, self.sample_time, field)
        return Trajectory(self.name, self.params, self.sample_time, self.t[:K], self.X[:K], self.Xd[:K], self.Xdd[:K])


def _first_out_of_reach(robot: Robot, X: np.ndarray) -> tuple[int | None, np.ndarray]:
    """(index of the first pose of X (K, 6) that a leg cannot reach, or None; those legs 1…6)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        geometry = leg_geometry(robot, X, check=False)
        bad = ~(geometry.margin >= 0.0) | ~np.isfinite(geometry.cos_psi) | ~np.isfinite(geometry.sin_psi)
    bad |= ~np.all(np.isfinite(X), axis=-1, keepdims=True)
    rows = np.flatnonzero(bad.any(axis=-1))
    if not rows.size:
        return None, np.array([], dtype=int)
    k = int(rows[0])
    return k, np.flatnonzero(bad[k]) + 1


# --------------------------------------------------------------------------------- parameters
def _non_negative(value, field: str) -> float:
    value = number(value, field)
    if value < 0.0:
        raise InvalidParameter(field, f"must be >= 0, got {value!r}")
    return value


def _integer(value, field: str, low: int, high: int | None = None) -> int:
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        whole = int(value)  # not through float: a large seed must keep every digit
    else:
        real = number(value, field)
        if real != round(real):
            raise InvalidParameter(field, f"must be an integer, got {value!r}")
        whole = int(real)
    if whole < low or (high is not None and whole > high):
        bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise InvalidParameter(field, f"must be {bounds}, got {whole}")
    return whole


def _vector(value, field: str, non_negative: bool = False) -> list:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(field, f"must be 6 numbers, got {value!r}") from exc
    if array.shape != (6,):
        raise InvalidParameter(field, f"must have 6 values (x, y, z, roll, pitch, yaw), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(field, "must be finite")
    if non_negative and np.any(array < 0.0):
        raise InvalidParameter(field, f"must be >= 0, got {array.tolist()}")
    return [float(v) for v in array]


def _amplitude(value, field: str) -> list:
    return _vector(value, field, non_negative=True)


def _order(value, field: str) -> int:
    # >= 3 keeps C B = C A B = 0, so that X'' is continuous at the samples (see `_random`)
    return _integer(value, field, 3, 12)


def _seed(value, field: str) -> int:
    return _integer(value, field, 0)


# --------------------------------------------------------------------------------- the paths
# Each takes the sample times t: (K,) [s], T_s [s] and the resolved parameters and returns
# X, Xd, Xdd: (K, 6).
def _sine(t, sample_time, p):
    A, w = np.array(p["amplitude"]), 2.0 * np.pi * p["frequency"]
    s, c = np.sin(w * t)[:, None], np.cos(w * t)[:, None]
    return np.array(p["center"]) + A * s, A * w * c, -A * w * w * s


def _spiral(t, sample_time, p):
    r, L, T = p["radius"], p["length"], p["duration"]
    w = 2.0 * np.pi * p["turns"] / T
    c, s = np.cos(w * t), np.sin(w * t)
    X = np.tile(np.array(p["center"]), (t.size, 1))
    Xd, Xdd = np.zeros_like(X), np.zeros_like(X)
    X[:, 0] += -0.5 * L + L * t / T
    X[:, 1] += r * c
    X[:, 2] += r * s
    Xd[:, 0] = L / T
    Xd[:, 1], Xd[:, 2] = -r * w * s, r * w * c
    Xdd[:, 1], Xdd[:, 2] = -r * w * w * c, -r * w * w * s
    return X, Xd, Xdd


def _square(t, sample_time, p):
    half, Tseg = 0.5 * p["edge"], p["segment_time"]
    corners = np.tile(np.array(p["center"]), (5, 1))
    corners[:, 0:2] += half * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]])
    # the last sample lies just before the end of segment 3; clipping guards against rounding
    j = np.minimum(np.floor(t / Tseg), 3).astype(int)
    tau = (t / Tseg - j)[:, None]
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    delta = corners[j + 1] - corners[j]
    return corners[j] + delta * s, delta * ds / Tseg, delta * dds / Tseg**2


def _random(t, sample_time, p):
    """Seeded white noise, one value per sample and axis held over the sample (zero-order hold),
    through a continuous-time Butterworth low-pass (`order`, `cutoff`), scaled per axis so that the
    peak |displacement| over the samples equals `amplitude`.

    The filter is the controllable canonical realisation (A, B, C) of H_1(s / ω_c), ω_c = 2π cutoff,
    with H_1 the unit-cut-off Butterworth (scaling time keeps its companion matrix well
    conditioned). The piecewise-constant input makes the sampled state recursion
    x(k+1) = A_d x(k) + B_d u(k), (A_d, B_d) from the matrix exponential of [[A, B], [0, 0]] T_s,
    exact. The relative degree is `order` >= 3, so C B = C A B = 0 and the derivatives are exact
    and continuous at the samples: y = C x, y' = C A x, y'' = C A² x. The state starts at zero,
    so the path starts at `center` at rest with zero acceleration. The noise is
    `default_rng(seed).standard_normal((K, 6))`: a longer path begins with the same input.
    """
    # deferred for start-up speed: scipy's signal and linalg take about half of the service's import
    # time, and only this kind needs them
    import scipy.linalg
    import scipy.signal

    z, poles, gain = scipy.signal.butter(p["order"], 1.0, analog=True, output="zpk")
    A1, B1, C, _ = scipy.signal.zpk2ss(z, poles, gain)
    wc = 2.0 * np.pi * p["cutoff"]
    A, B = wc * A1, wc * B1
    n = A.shape[0]
    augmented = np.zeros((n + 1, n + 1))
    augmented[:n, :n], augmented[:n, n:] = A, B
    phi = scipy.linalg.expm(augmented * sample_time)
    Ad, Bd = phi[:n, :n], phi[:n, n:]

    u = np.random.default_rng(p["seed"]).standard_normal((t.size, 6))
    states = np.empty((t.size, n, 6))
    x = np.zeros((n, 6))
    for k in range(t.size):  # the one linear recursion: 8x8 by 8x6 per sample, all axes at once
        states[k] = x
        x = Ad @ x + Bd * u[k]
    outputs = [C, C @ A, C @ A @ A]
    y, yd, ydd = (np.einsum("n,knm->km", row[0], states) for row in outputs)

    peak = np.max(np.abs(y), axis=0)
    scale = np.divide(np.array(p["amplitude"]), peak, out=np.zeros(6), where=peak > 0.0)
    return np.array(p["center"]) + scale * y, scale * yd, scale * ydd


def _below_nyquist(p, sample_time):
    if p["cutoff"] > 0.5 / sample_time:
        raise InvalidParameter(
            "trajectory_params.cutoff",
            f"must be <= the Nyquist frequency {0.5 / sample_time:g} Hz, got {p['cutoff']!r}",
        )
    return p


# --------------------------------------------------------------------------------- the kinds
class _Kind(NamedTuple):
    """A path kind: what `make_trajectory` needs to resolve its parameters and sample it."""

    build: Callable  # (t (K,) [s], T_s [s], resolved parameters) -> X, Xd, Xdd (K, 6)
    parameters: dict[str, tuple[Any, Callable]]  # name -> (default, validator returning a plain value)
    length: tuple[str, float] = ("duration", 1.0)  # the path lasts factor × this parameter [s]
    # (resolved parameters, T_s) -> the parameters (completed where one depends on another), raises
    # `InvalidParameter`
    check: Callable | None = None


# Each parameter's check, whichever kind takes it (its default and the kinds that take it: `sim.names`).
_CHECKS: dict[str, Callable] = {
    "amplitude": _amplitude,
    "frequency": positive,
    "duration": positive,
    "center": _vector,
    "radius": _non_negative,
    "length": _non_negative,
    "turns": _non_negative,
    "edge": _non_negative,
    "segment_time": positive,
    "cutoff": positive,
    "order": _order,
    "seed": _seed,
    "waypoints": waypoints.check_rows,
}

# A kind's own check of a parameter others check otherwise: the waypoints' duration may be left out.
_KIND_CHECKS: dict[str, dict[str, Callable]] = {"waypoints": {"duration": waypoints.optional_duration}}

# Each kind's builder and its own check, beside its parameters in `sim.names.PATH_KINDS` (a test checks
# that both name the kinds of `sim.names.TRAJECTORIES`, in its order).
_BUILDERS: dict[str, tuple[Callable, Callable | None]] = {
    "sine": (_sine, None),
    "spiral": (_spiral, None),
    "square": (_square, None),
    "random": (_random, _below_nyquist),
    "waypoints": (waypoints.build, waypoints.complete_timing),
}

_KINDS: dict[str, _Kind] = {
    kind: _Kind(
        build,
        {
            name: (default, _KIND_CHECKS.get(kind, {}).get(name, _CHECKS[name]))
            for name, default in PATH_KINDS[kind].items()
        },
        length=PATH_LENGTH[kind],
        check=check,
    )
    for kind, (build, check) in _BUILDERS.items()
}


def _kind(kind: str) -> _Kind:
    if kind not in _KINDS:
        raise InvalidParameter("trajectory", f"unknown kind {kind!r}; expected one of {', '.join(TRAJECTORIES)}")
    return _KINDS[kind]


def make_trajectory(kind: str, *, sample_time: float = 1e-3, **params) -> Trajectory:
    """The sampled path of `kind` (one of `TRAJECTORIES`) with `params` overriding its defaults.

    Parameters (SI; 6-vectors are (x, y, z, roll, pitch, yaw) [m, m, m, rad, rad, rad]):
    - sine: X = center + amplitude · sin(2π frequency t); `amplitude` (6,), `frequency` [Hz],
      `duration` [s], `center` (6,).
    - spiral: a helix about the line through `center` parallel to x, angles fixed at center's:
      x = c_x - L/2 + L t/T, y = c_y + r cos(2π n t/T), z = c_z + r sin(2π n t/T);
      `radius` r [m], `length` L [m], `turns` n, `duration` T [s], `center` (6,).
    - square: a square of `edge` [m] in the x–y plane centred on `center`, from the corner
      (-e/2, -e/2) counter-clockwise, each edge a rest-to-rest quintic s(τ) = 10τ³ - 15τ⁴ + 6τ⁵
      lasting `segment_time` [s]; the duration is 4 · segment_time.
    - random: filtered seeded noise (see `_random`); `amplitude` (6,) peak displacement per axis,
      `cutoff` [Hz] (at most the Nyquist frequency), `order` in [3, 12], `duration` [s],
      `seed` (int >= 0), `center` (6,), where the path starts at rest.
    - waypoints: a clamped quintic spline through `waypoints` (see `sim.waypoints.build`), required: (n, 7)
      rows [t, x, y, z, roll, pitch, yaw], 2 ≤ n ≤ `MAX_WAYPOINTS`, times strictly increasing from
      0, the last a whole number of samples; `duration` [s] takes the head (default: the last time).
    `sample_time` T_s [s] is in (0, 0.1]; the duration must be a whole number of samples.
    Raises `InvalidParameter` for an unknown kind or parameter or an invalid value.
    """
    spec = _kind(kind)
    sample_time = checked_sample_time(sample_time)
    unknown = sorted(set(params) - set(spec.parameters))
    if unknown:
        raise InvalidParameter(
            f"trajectory_params.{unknown[0]}",
            f"unknown parameter of the {kind} trajectory; expected some of {', '.join(spec.parameters)}",
        )
    resolved = {}
    for name, (default, check) in spec.parameters.items():
        resolved[name] = check(params.get(name, default), f"trajectory_params.{name}")
    if spec.check is not None:
        resolved = spec.check(resolved, sample_time)

    name, factor = spec.length
    K = whole_samples(factor * resolved[name], sample_time, f"trajectory_params.{name}")
    t = np.arange(K) * sample_time
    X, Xd, Xdd = spec.build(t, sample_time, resolved)
    return Trajectory(kind, resolved, sample_time, t, X, Xd, Xdd)
