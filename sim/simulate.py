"""Scenario, Result and `evaluate()`: one batched closed-loop simulation of a whole population.

The closed loop at sample k = 0 … K-1 (t_k = k T_s), for every individual at once:
1. the true joint angles ψ(k) follow from the plant's state by the closed-form inverse kinematics,
   unwrapped against ψ(k-1); the cost of Eq. 12 and the e_MS sum take the true ψ(k) and X(k);
2. the loop has diverged at k if the state is not finite, the pose is out of reach or a joint
   error exceeds π: the individual stops and is charged the penalty of `sim.cost`;
3. the controller sees e(k) = ψ_ref(k) - (ψ(k) + noise(k)) and commands u(k) (plus the
   feedforward u_ID(k) for `model_based`), clipped to ±τ_max: the torque applied;
4. the plant integrates one step of RK4 over [t_k, t_k+1) with that torque held.
This module is the readable reference (the `numpy` engine); `sim._compiled` is the same loop as a
numba kernel. Both take the same `Prepared` inputs and return the same `LoopSums`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from . import controllers as _controllers
from ._checks import checked_sample_time, number, positive, whole_samples
from .cost import LoopSums, summarise
from .dynamics import _accelerations_from_twist, _twist_equations, gravity_torque, inverse_dynamics
from .errors import InvalidParameter
from .kinematics import leg_geometry, wrap_angle
from .names import ENGINES, FEEDFORWARD, INTEGRATORS, TRAJECTORIES
from .robot import Robot
from .trajectories import Trajectory, make_trajectory

__all__ = ["Scenario", "Result", "Series", "evaluate", "ENGINES", "FEEDFORWARD", "INTEGRATORS"]


def _choice(field, value, allowed):
    if value not in allowed:
        raise InvalidParameter(field, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Scenario:
    """Everything of a closed-loop run except the gains. All keywords are optional.

    controller: "pid", "fic", "observer_pd" or "model_based".
    trajectory: a name ("spiral", "sine", "square", "random") built with `trajectory_params`
        at `sample_time`, or a ready `Trajectory`.
    duration: [s] simulate only the path's first `duration` seconds (None: the whole path); it
        must be a whole number of samples.
    noise_std: [rad] std of the white noise on the measured joint angles; seed: its generator's seed.
    sample_time: [s] control period T_s, also the integration step.
    integrator: "rk4" (one step per sample).
    engine: "compiled" (numba, the default) or "numpy" (the reference).
    feedforward: "gravity" (the paper's) or "full" inverse dynamics, for `model_based`.
    fic_form: "positional" (a fuzzy PD, the default) or "incremental" (the paper's fuzzy PI).
    robot: the plant; model_robot: what the feedforward believes (None: the plant itself).
    """

    controller: str = "model_based"
    trajectory: Any = "spiral"
    trajectory_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    duration: float | None = None
    noise_std: float = 1e-3
    seed: int = 0
    sample_time: float = 1e-3
    integrator: str = "rk4"
    engine: str = "compiled"
    feedforward: str = "gravity"
    fic_form: str = "positional"
    robot: Robot = dataclasses.field(default_factory=Robot.default)
    model_robot: Robot | None = None

    def __post_init__(self):
        _choice("controller", self.controller, _controllers.CONTROLLERS)
        _choice("engine", self.engine, ENGINES)
        _choice("feedforward", self.feedforward, FEEDFORWARD)
        _choice("fic_form", self.fic_form, _controllers.FIC_FORMS)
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
        if not 0.0 <= noise_std <= 0.1:
            raise InvalidParameter("noise_std", f"must be between 0 and 0.1 rad, got {noise_std}")
        object.__setattr__(self, "noise_std", noise_std)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidParameter("seed", f"must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.robot, Robot):
            raise InvalidParameter("robot", "must be a sim.Robot")
        if self.model_robot is not None and not isinstance(self.model_robot, Robot):
            raise InvalidParameter("model_robot", "must be a sim.Robot or None")

    def replace(self, **changes) -> Scenario:
        """A copy with the given keywords changed (validated)."""
        return dataclasses.replace(self, **changes)

    @property
    def gain_names(self) -> tuple[str, ...]:
        """The gains `evaluate` needs for this scenario's controller."""
        return _controllers.gain_names(self.controller)

    @cached_property
    def reference(self) -> Trajectory:
        """The reference path as simulated (its first `duration` seconds), checked against the workspace."""
        if isinstance(self.trajectory, Trajectory):
            path = self.trajectory
        else:
            path = make_trajectory(self.trajectory, sample_time=self.sample_time, **self.trajectory_params)
        if self.duration is not None:
            path = path.head(self.duration)
        path.check_reach(self.robot)
        if self.model_robot is not None and self.controller == "model_based":
            path.check_reach(self.model_robot)
        return path

    @cached_property
    def prepared(self) -> Prepared:
        """The arrays every engine consumes: reference, joint reference, feedforward, noise."""
        path = self.reference
        K = path.t.shape[0]
        psi_ref = path.psi(self.robot)
        feedforward = np.zeros((K, 6))
        if self.controller == "model_based":
            model = self.model_robot or self.robot
            if self.feedforward == "gravity":
                feedforward = gravity_torque(model, path.X)
            else:
                feedforward = inverse_dynamics(model, path.X, path.Xd, path.Xdd)
        noise = np.random.default_rng(self.seed).normal(0.0, self.noise_std, size=(K, 6))
        arrays = [path.X, path.Xd, psi_ref, feedforward, noise]
        for array in arrays:
            array.flags.writeable = False
        return Prepared(self.robot, path.t, path.X, path.Xd, psi_ref, feedforward, noise, self.sample_time)


class Prepared(NamedTuple):
    """Inputs of a closed-loop engine; arrays (K, 6) in SI units unless noted."""

    robot: Robot
    t: np.ndarray  # (K,) [s]
    X_ref: np.ndarray  # pose [m, rad]
    Xd_ref: np.ndarray  # rates [m/s, rad/s]
    psi_ref: np.ndarray  # joint angles, unwrapped [rad]
    feedforward: np.ndarray  # u_ID [N·m]; zero for controllers without one
    noise: np.ndarray  # sensor noise [rad]
    sample_time: float  # [s]


@dataclasses.dataclass(frozen=True)
class Series:
    """Time series of a run; arrays (T, N, 6) (t: (T,)). Samples after an individual diverged are NaN."""

    t: np.ndarray  # (T,) [s]
    X: np.ndarray  # pose [m, rad]
    X_ref: np.ndarray
    psi: np.ndarray  # true joint angles [rad]
    psi_ref: np.ndarray
    tau: np.ndarray  # applied torque [N·m]

    def __getitem__(self, name):
        return getattr(self, name)


@dataclasses.dataclass(frozen=True)
class Result:
    """Per individual: cost (N,) Eq. 12 [SI]; e_ms (N,) Eq. 13 [deg², inf if diverged];
    diverged (N,) bool; diverged_at (N,) the sample of divergence (K if none); torque_peak and
    torque_rms (N, 6) [N·m]; engine: the engine that produced it; series when asked for."""

    cost: np.ndarray
    e_ms: np.ndarray
    diverged: np.ndarray
    diverged_at: np.ndarray
    torque_peak: np.ndarray
    torque_rms: np.ndarray
    engine: str
    samples: int
    series: Series | None = None


def check_gains(controller: str, gains: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Validate gains once at the boundary: each name -> (N, 6) float array, finite, non-negative."""
    if not isinstance(gains, Mapping):
        raise InvalidParameter("gains", "must map gain names to arrays")
    expected = _controllers.gain_names(controller)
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


def evaluate(scenario: Scenario, gains: Mapping[str, Any], *, series: bool = False) -> Result:
    """Simulate the closed loop for a population of gain sets and return its costs.

    gains: each of `scenario.gain_names` -> (N, 6) per-joint gains [SI] (a (6,) array means N = 1).
    With `series`, the result also holds the time series (T = K samples) for plots.
    Individual k's figures do not depend on the other individuals of the batch, bit for bit.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameter("scenario", "must be a sim.Scenario")
    checked = check_gains(scenario.controller, gains)
    prepared = scenario.prepared
    if scenario.engine == "numpy":
        sums, recorded = run_numpy(prepared, scenario.controller, checked, fic_form=scenario.fic_form, series=series)
    else:
        from . import _compiled

        sums, recorded = _compiled.run(
            prepared, scenario.controller, checked, fic_form=scenario.fic_form, series=series
        )
    K = prepared.t.shape[0]
    out = summarise(sums, K)
    result_series = None
    if series:
        n = sums.cost_sum.shape[0]
        result_series = Series(
            t=prepared.t,
            X_ref=np.broadcast_to(prepared.X_ref[:, None, :], (K, n, 6)),
            psi_ref=np.broadcast_to(prepared.psi_ref[:, None, :], (K, n, 6)),
            **recorded,
        )
    return Result(engine=scenario.engine, samples=K, series=result_series, **out)


# ----------------------------------------------------------------------------- the numpy engine
def _derivatives(robot: Robot, X, Xd, tau):
    equations = _twist_equations(robot, X, Xd, check=False)
    return Xd, _accelerations_from_twist(equations, X, Xd, tau, robot.b)


def rk4_step(robot: Robot, X, Xd, tau, dt):
    """One RK4 step of the plant with tau held. X, Xd: (N, 6); tau: (N, 6) [N·m]; dt [s]."""
    k1x, k1v = _derivatives(robot, X, Xd, tau)
    k2x, k2v = _derivatives(robot, X + 0.5 * dt * k1x, Xd + 0.5 * dt * k1v, tau)
    k3x, k3v = _derivatives(robot, X + 0.5 * dt * k2x, Xd + 0.5 * dt * k2v, tau)
    k4x, k4v = _derivatives(robot, X + dt * k3x, Xd + dt * k3v, tau)
    X_new = X + (dt / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    Xd_new = Xd + (dt / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return X_new, Xd_new


def squared_sum(d: np.ndarray) -> np.ndarray:
    """Σ_i d_i² over the last axis (6) in a fixed order, so a row's sum never depends on the batch."""
    total = d[..., 0] * d[..., 0]
    for i in range(1, d.shape[-1]):
        total = total + d[..., i] * d[..., i]
    return total


def run_numpy(prepared: Prepared, controller: str, gains: dict, *, fic_form="positional", series=False):
    """The reference closed loop. gains: name -> (N, 6). Returns (LoopSums, recorded series or None)."""
    robot, dt = prepared.robot, prepared.sample_time
    K = prepared.t.shape[0]
    n = next(iter(gains.values())).shape[0]
    law = _controllers.make_controller(controller, gains, dt, fic_form=fic_form)
    tau_max = robot.tau_max

    active = np.arange(n)  # individuals still in the loop; diverged ones are dropped
    X = np.repeat(prepared.X_ref[:1], n, axis=0)
    Xd = np.repeat(prepared.Xd_ref[:1], n, axis=0)
    psi_prev = np.repeat(prepared.psi_ref[:1], n, axis=0)
    tau = np.zeros((n, 6))
    cost_sum = np.zeros(n)
    joint_sq_deg = np.zeros(n)
    diverged_at = np.full(n, K, dtype=np.int64)
    torque_peak = np.zeros((n, 6))
    torque_sq = np.zeros((n, 6))
    recorded = None
    if series:
        recorded = {name: np.full((K, n, 6), np.nan) for name in ("X", "psi", "tau")}

    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for k in range(K):
            geometry = leg_geometry(robot, X, check=False)
            psi = psi_prev + wrap_angle(np.arctan2(geometry.sin_psi, geometry.cos_psi) - psi_prev)
            joint_error = prepared.psi_ref[k] - psi
            bad = (
                ~np.all(np.isfinite(X), axis=1)
                | ~np.all(np.isfinite(Xd), axis=1)
                | ~np.all(geometry.margin >= 0.0, axis=1)
                | ~np.all(np.abs(joint_error) <= np.pi, axis=1)
            )
            if np.any(bad):
                diverged_at[active[bad]] = k
                keep = np.flatnonzero(~bad)
                active = active[keep]
                X, Xd, psi, joint_error, tau = X[keep], Xd[keep], psi[keep], joint_error[keep], tau[keep]
                law.keep(keep)
                if active.size == 0:
                    break
            pose_error = prepared.X_ref[k] - X
            cost_sum[active] += squared_sum(joint_error) + squared_sum(pose_error)
            joint_sq_deg[active] += squared_sum(joint_error * (180.0 / np.pi))

            measured_error = prepared.psi_ref[k] - (psi + prepared.noise[k])
            u = law.control(measured_error, tau) + prepared.feedforward[k]
            tau = np.clip(u, -tau_max, tau_max)
            torque_peak[active] = np.maximum(torque_peak[active], np.abs(tau))
            torque_sq[active] += tau * tau
            if recorded is not None:
                recorded["X"][k, active] = X
                recorded["psi"][k, active] = psi
                recorded["tau"][k, active] = tau
            psi_prev = psi
            if k + 1 < K:
                X, Xd = rk4_step(robot, X, Xd, tau, dt)
    return LoopSums(cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq), recorded
