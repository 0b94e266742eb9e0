"""What a closed-loop run is asked and what it returns: Scenario, Prepared, Result, Series, check_gains.

A `Scenario` is everything of a run but the gains; `Scenario.prepared` holds the arrays every
engine consumes; `check_gains` validates the gains once at the boundary; an engine's sums become
a `Result` (with a `Series` when the time series are asked for) in `sim.simulate.evaluate`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Hashable, Mapping
from typing import Any, NamedTuple

import numpy as np

from ._checks import checked_sample_time, number, positive, whole_samples
from ._lazy import lazy_property
from ._paths import Kept, checked_path, path_key
from .actuator import check_coulomb_velocity
from .controllers.registry import controller as controller_declaration
from .controllers.tracks import controller_tracks
from .errors import InvalidParameter
from .names import (
    CONTROLLERS,
    ENGINES,
    FEEDFORWARD,
    FIC_FORMS,
    INTEGRATORS,
    MAX_DELAY_SAMPLES,
    MAX_ENCODER_RESOLUTION,
    MAX_NOISE_STD,
    TRAJECTORIES,
    gain_names,
)
from .robot import Robot
from .trajectories import Trajectory, make_trajectory

__all__ = [
    "Scenario",
    "Prepared",
    "Result",
    "Series",
    "check_gains",
    "MAX_NOISE_STD",
    "MAX_ENCODER_RESOLUTION",
    "MAX_DELAY_SAMPLES",
]


MAX_SHARED = 32
"""Arrays of `Scenario.prepared` kept for equal scenarios, the most recently used: the joint reference
and each controller's tracks (computed torque's on the default spiral: about 0.8 MB)."""

_shared = Kept(MAX_SHARED)


def _shared_value(key: Hashable | None, build: Callable[[], Any]) -> Any:
    """The value of `key`, built by `build` unless one is kept. The joint reference and the tracks are pure
    functions of the path's key and the robots and options that the key names, and their arrays are
    read-only: the scenarios of one job (its seeds, its replicas, each `replace`) ask for the same ones,
    and building them is most of `prepared` (computed torque's tracks: some 30 ms)."""
    return _shared.get(key, build)


def _choice(field, value, allowed):
    if value not in allowed:
        raise InvalidParameter(field, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Scenario:
    """Everything of a closed-loop run except the gains. All keywords are optional.

    controller: one of `sim.CONTROLLERS`.
    trajectory: one of `sim.TRAJECTORIES`, built with `trajectory_params` at `sample_time`, or a
        ready `Trajectory`.
    duration: [s] simulate only the path's first `duration` seconds (None: the whole path); it
        must be a whole number of samples.
    noise_std: [rad] std of the white noise on the measured joint angles; seed: its generator's seed.
    encoder_resolution: [rad] the encoder's step: the measured angle (after the noise) is rounded to
        the nearest multiple of it (`sim.sensor.quantise`); None or 0: not quantised.
    delay_samples: the controller sees the measurement of d whole samples before (before sample d,
        the first measurement); 0: none.
    sample_time: [s] control period T_s, also the integration step.
    integrator: one of `sim.names.INTEGRATORS` ("rk4": one step per sample).
    engine: one of `sim.ENGINES`: "compiled" (numba, the default) or "numpy" (the reference).
    feedforward: one of `sim.FEEDFORWARD`, for `model_based` (`sim.controllers.feedforward_torque`).
    fic_form: one of `sim.FIC_FORMS`: "positional" (a fuzzy PD, the default) or "incremental".
    robot: the plant; model_robot: what the controller's model-based terms believe, the feedforward's
        and computed torque's (None: the plant itself).
    torque_ref: [N·m] τ_ref of the effort (`sim.cost.effort`); None: the plant's τ_max.
    """

    controller: str = "model_based"
    trajectory: Any = "spiral"
    trajectory_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    duration: float | None = None
    noise_std: float = 1e-3
    seed: int = 0
    encoder_resolution: float | None = None
    delay_samples: int = 0
    sample_time: float = 1e-3
    integrator: str = "rk4"
    engine: str = "compiled"
    feedforward: str = "gravity"
    fic_form: str = "positional"
    robot: Robot = dataclasses.field(default_factory=Robot.default)
    model_robot: Robot | None = None
    torque_ref: float | None = None

    def __post_init__(self):
        _choice("controller", self.controller, CONTROLLERS)
        _choice("engine", self.engine, ENGINES)
        _choice("feedforward", self.feedforward, FEEDFORWARD)
        _choice("fic_form", self.fic_form, FIC_FORMS)
        _choice("integrator", self.integrator, INTEGRATORS)
        if isinstance(self.trajectory, Trajectory):
            if self.trajectory_params:
                raise InvalidParameter("trajectory_params", "must be empty when a ready Trajectory is given")
        elif isinstance(self.trajectory, str):
            _choice("trajectory", self.trajectory, TRAJECTORIES)
        else:
            raise InvalidParameter(
                "trajectory", f"must be a name or a Trajectory, got {type(self.trajectory).__name__}"
            )
        if not isinstance(self.trajectory_params, Mapping):
            raise InvalidParameter("trajectory_params", "must be a mapping of parameter names to values")
        object.__setattr__(self, "trajectory_params", dict(self.trajectory_params))
        ts = checked_sample_time(self.sample_time)
        object.__setattr__(self, "sample_time", ts)
        if isinstance(self.trajectory, Trajectory) and not math.isclose(self.trajectory.sample_time, ts, rel_tol=1e-12):
            raise InvalidParameter(
                "sample_time", f"must equal the trajectory's sample time {self.trajectory.sample_time:g} s"
            )
        if self.duration is not None:
            duration = positive(self.duration, "duration")
            whole_samples(duration, ts, "duration")
            object.__setattr__(self, "duration", duration)
        noise_std = number(self.noise_std, "noise_std")
        if not 0.0 <= noise_std <= MAX_NOISE_STD:
            raise InvalidParameter("noise_std", f"must be between 0 and {MAX_NOISE_STD:g} rad, got {noise_std}")
        object.__setattr__(self, "noise_std", noise_std)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidParameter("seed", f"must be a non-negative integer, got {self.seed!r}")
        if self.encoder_resolution is not None:
            resolution = number(self.encoder_resolution, "encoder_resolution")
            if not 0.0 <= resolution <= MAX_ENCODER_RESOLUTION:
                raise InvalidParameter(
                    "encoder_resolution", f"must be between 0 and {MAX_ENCODER_RESOLUTION} rad, got {resolution}"
                )
            object.__setattr__(self, "encoder_resolution", resolution)
        delay = self.delay_samples
        if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or not 0 <= delay <= MAX_DELAY_SAMPLES:
            raise InvalidParameter(
                "delay_samples", f"must be a whole number of samples from 0 to {MAX_DELAY_SAMPLES}, got {delay!r}"
            )
        object.__setattr__(self, "delay_samples", int(delay))
        if not isinstance(self.robot, Robot):
            raise InvalidParameter("robot", "must be a sim.Robot")
        check_coulomb_velocity(self.robot, ts)
        if self.model_robot is not None and not isinstance(self.model_robot, Robot):
            raise InvalidParameter("model_robot", "must be a sim.Robot or None")
        if self.torque_ref is not None:
            object.__setattr__(self, "torque_ref", positive(self.torque_ref, "torque_ref"))

    def replace(self, **changes) -> Scenario:
        """A copy with the given keywords changed (validated)."""
        return dataclasses.replace(self, **changes)

    @property
    def gain_names(self) -> tuple[str, ...]:
        """The gains `evaluate` needs for this scenario's controller."""
        return gain_names(self.controller)

    @property
    def torque_reference(self) -> float:
        """τ_ref of the effort [N·m]: `torque_ref`, else the plant's τ_max (inf, the effort undefined,
        when the plant has no torque limit and no `torque_ref` is given)."""
        return self.robot.tau_max if self.torque_ref is None else self.torque_ref

    @lazy_property
    def reference(self) -> Trajectory:
        """The reference path as simulated (its first `duration` seconds), checked against the
        workspace; one path is shared by the scenarios that ask for the same (`sim._paths`)."""
        robots = self._reaching

        def build() -> Trajectory:
            if isinstance(self.trajectory, Trajectory):
                path = self.trajectory
            else:
                path = make_trajectory(self.trajectory, sample_time=self.sample_time, **self.trajectory_params)
            if self.duration is not None:
                path = path.head(self.duration)
            for robot in robots:
                path.check_reach(robot)
            return path

        return checked_path(self._path_key, build)

    @lazy_property
    def _path_key(self) -> Hashable | None:
        """The key of the reference path (`sim._paths`), None for a ready `Trajectory` (not shared)."""
        if isinstance(self.trajectory, Trajectory):
            return None
        return path_key(self.trajectory, self.trajectory_params, self.sample_time, self.duration, self._reaching)

    @property
    def _reaching(self) -> tuple[Robot, ...]:
        """The robots the reference is checked against."""
        if self.model_robot is not None and controller_declaration(self.controller).tracks:
            # the controller's tracks are computed along this path for the model robot: it must reach it too
            return (self.robot, self.model_robot)
        return (self.robot,)

    def _tracks_key(self) -> Hashable | None:
        """The key of the controller's tracks along the whole path: what they are a function of."""
        if self._path_key is None:
            return None
        definition = controller_declaration(self.controller)
        return ("tracks", self._path_key, self.model_robot or self.robot, tuple(definition.tracks), self.feedforward)

    def _tracks(self) -> dict[str, np.ndarray]:
        """The controller's tracks along the whole reference (`sim.controllers.tracks`), shared by equal scenarios."""
        model = self.model_robot or self.robot

        def build():
            return controller_tracks(
                controller_declaration(self.controller), model, self.reference, feedforward=self.feedforward
            )

        return dict(_shared_value(self._tracks_key(), build))

    def tracks_at(self, samples) -> dict[str, np.ndarray]:
        """The controller's tracks at the reference's samples `samples` (P,) int: name -> (P, 6) or (P, 6, 6)
        [SI], `prepared.tracks[name][samples]` bit for bit. Where neither this scenario nor an equal one
        has computed the whole path's, only these samples are computed (the tracks are computed sample
        by sample): the margins read computed torque's inertia at 20 frozen poses of 2,000 samples."""
        samples = np.asarray(samples, dtype=np.int64)
        key = self._tracks_key()
        prepared = self.__dict__.get("prepared")  # where `lazy_property` keeps it, once computed
        if prepared is not None:
            return {name: values[samples] for name, values in prepared.tracks.items()}
        if key is not None:
            whole = _shared.peek(key)
            if whole is not None:
                return {name: values[samples] for name, values in whole.items()}
        path = self.reference
        rows = (path.t[samples], path.X[samples], path.Xd[samples], path.Xdd[samples])
        part = Trajectory(path.name, path.params, path.sample_time, *rows)
        model = self.model_robot or self.robot
        return controller_tracks(controller_declaration(self.controller), model, part, feedforward=self.feedforward)

    @lazy_property
    def prepared(self) -> Prepared:
        """The arrays every engine consumes: reference, joint reference, noise, and the tracks the controller
        reads (`sim.controllers.tracks`: model_based's u_ID of Eq. 10, computed torque's terms), computed
        for the model robot. Computed once per scenario: they do not depend on the gains."""
        path = self.reference
        K = path.t.shape[0]
        psi_key = None if self._path_key is None else ("psi", self._path_key, self.robot)
        psi_ref = _shared_value(psi_key, lambda: _readonly(path.psi(self.robot)))
        tracks = self._tracks()
        noise = np.random.default_rng(self.seed).normal(0.0, self.noise_std, size=(K, 6))
        for array in (path.X, path.Xd, noise):
            array.flags.writeable = False
        return Prepared(
            self.robot,
            path.t,
            path.X,
            path.Xd,
            psi_ref,
            tracks,
            noise,
            self.sample_time,
            self.encoder_resolution or 0.0,
            self.delay_samples,
        )


def _readonly(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class Prepared(NamedTuple):
    """Inputs of a closed-loop engine; arrays (K, 6) in SI units unless noted."""

    robot: Robot
    t: np.ndarray  # (K,) [s]
    X_ref: np.ndarray  # pose [m, rad]
    Xd_ref: np.ndarray  # rates [m/s, rad/s]
    psi_ref: np.ndarray  # joint angles, unwrapped [rad]
    tracks: dict[str, np.ndarray]  # the controller's tracks by name, (K, 6) or (K, 6, 6), each read-only
    noise: np.ndarray  # sensor noise [rad]
    sample_time: float  # [s]
    encoder_resolution: float  # [rad], 0: not quantised
    delay_samples: int  # measurement delay [samples]

    @property
    def feedforward(self) -> np.ndarray | None:
        """u_ID of Eq. 10 (K, 6) [N·m] for a controller that adds it (model_based), else None."""
        return self.tracks.get("feedforward")


@dataclasses.dataclass(frozen=True)
class Series:
    """Time series of a run; arrays (T, N, 6) (t: (T,)). Samples after an individual diverged are NaN."""

    t: np.ndarray  # (T,) [s]
    X: np.ndarray  # pose [m, rad]
    X_ref: np.ndarray
    psi: np.ndarray  # true joint angles [rad]
    psi_ref: np.ndarray
    tau: np.ndarray  # applied torque [N·m]
    psi_measured: np.ndarray  # the joint angles the controller saw: noisy, quantised, delayed [rad]

    def __getitem__(self, name):
        return getattr(self, name)


@dataclasses.dataclass(frozen=True)
class Result:
    """Per individual: cost (N,) Eq. 12 [SI] (the penalty if diverged); e_ms (N,) Eq. 13 [deg², inf if diverged];
    diverged (N,) bool; diverged_at (N,) the sample of divergence (K if none); torque_peak and
    torque_rms (N, 6) [N·m]; effort (N,) [1] (`sim.cost.effort`: inf if diverged, NaN for all when
    τ_ref is undefined); saturation (N,) [1] the share of the samples simulated whose command was
    clipped (`sim.cost.sample_saturated`); engine: the engine that produced it; samples: K; series
    when asked for. Torque figures and saturation cover the samples simulated (k_div of them if diverged)."""

    cost: np.ndarray
    e_ms: np.ndarray
    diverged: np.ndarray
    diverged_at: np.ndarray
    torque_peak: np.ndarray
    torque_rms: np.ndarray
    effort: np.ndarray
    saturation: np.ndarray
    engine: str
    samples: int
    series: Series | None = None


def check_gains(controller: str, gains: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Validate gains once at the boundary: each name -> (N, 6) float array, finite, non-negative."""
    if not isinstance(gains, Mapping):
        raise InvalidParameter("gains", "must map gain names to arrays")
    expected = gain_names(controller)
    unknown = sorted(set(gains) - set(expected))
    if unknown:
        raise InvalidParameter(f"gains.{unknown[0]}", f"is not a gain of {controller}; it takes {', '.join(expected)}")
    missing = [name for name in expected if name not in gains]
    if missing:
        raise InvalidParameter(f"gains.{missing[0]}", f"is missing; {controller} takes {', '.join(expected)}")
    checked, n = {}, None
    for name in expected:
        try:
            value = np.array(gains[name], dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"gains.{name}", "must be an array of numbers") from exc
        if value.shape == (6,):
            value = value[None, :]
        if value.ndim != 2 or value.shape[1] != 6 or value.shape[0] < 1:
            raise InvalidParameter(f"gains.{name}", f"must have shape (N, 6) or (6,), got {np.shape(gains[name])}")
        if n is not None and value.shape[0] != n:
            raise InvalidParameter(f"gains.{name}", f"has {value.shape[0]} individuals, the other gains {n}")
        n = value.shape[0]
        if not np.all(np.isfinite(value)):
            raise InvalidParameter(f"gains.{name}", "must be finite")
        if np.any(value < 0.0):
            raise InvalidParameter(f"gains.{name}", "must be non-negative")
        value.flags.writeable = False
        checked[name] = value
    return checked
