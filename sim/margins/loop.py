"""The discrete loop of a gain set at a frozen pose: plant (zero-order hold), measurement delay z⁻ᵈ,
the controller's linear form, the actuator lag, closed at the plant's torque input.

At sample k the engines measure ψ(k), the controller sees e(k) = -δψ(k - d) about the reference,
commands u(k) = C x_c + D e (its linear form, `sim.controllers.linear_form`), the lag makes
y(k) = a y(k-1) + (1 - a) u(k) and y(k) is held over the step: so the loop transfer broken at the
plant's input is L(z) = (1 - a) z/(z - a) · z⁻ᵈ · K(z) · P(z), with P(z) = C_p (zI - Φ)⁻¹ Γ. The
feedforward is an input of the loop and does not enter it. A loop-gain factor k multiplies the
gains that scale the feedback command (the registry's `loop_gains`), which is the command's
feedback part times k: the form's C and D times k (the observers' gains are not scaled). A law whose
matrix track only multiplies its command from the left (computed torque's M_q) has its form built
once per gain set at the identity and taken times each pose's matrix (`Factored`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from ..actuator import lag_factor
from ..controllers.linear import linear_form
from ..controllers.registry import controller as declaration
from ..errors import InvalidParameter
from .linearise import FrozenPlant

__all__ = ["ControllerForms", "Factored", "Loop", "gain_sets", "controller_forms"]


def gain_sets(controller: str, gains) -> np.ndarray:
    """The gain sets as (N, p, 6) [SI], p the controller's gains in their canonical order.

    gains: (N, p) or (p,) one value per gain for all joints; (N, p, 6) or (p, 6) per joint; or, as
    the engines take them, a mapping name -> scalar, (6,) or (N, 6). Raises `InvalidParameter`
    naming `gains` (or `gains.<name>`) for a wrong shape or a negative or non-finite value."""
    names = declaration(controller).gain_names
    if isinstance(gains, Mapping):
        missing = [name for name in names if name not in gains]
        unknown = sorted(set(gains) - set(names))
        if missing or unknown:
            field = f"gains.{(missing or unknown)[0]}"
            raise InvalidParameter(field, f"{controller} takes exactly {', '.join(names)}")
        columns = []
        for name in names:
            value = np.asarray(gains[name], dtype=float)
            if value.ndim > 2 or (value.ndim >= 1 and value.shape[-1] != 6):
                raise InvalidParameter(f"gains.{name}", f"must be a number, (6,) or (N, 6), got {value.shape}")
            columns.append(np.broadcast_to(value, value.shape[:-1] + (6,) if value.ndim else (6,)))
        count = max((c.shape[0] for c in columns if c.ndim == 2), default=None)
        columns = [np.broadcast_to(c, (count or 1, 6)) if c.ndim == 1 else c for c in columns]
        try:
            sets = np.stack(columns, axis=1)
        except ValueError:
            raise InvalidParameter("gains", "every gain must have the same number N of gain sets") from None
    else:
        try:
            sets = np.array(gains, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameter("gains", "must be an array of numbers") from None
        p = len(names)
        if sets.ndim == 1:
            sets = sets[None]
        if sets.ndim == 2 and sets.shape[1] == p:
            sets = np.repeat(sets[:, :, None], 6, axis=2)
        elif sets.ndim == 3 and sets.shape[1:] == (p, 6):
            pass
        elif sets.ndim == 2 and sets.shape == (p, 6):
            sets = sets[None]
        else:
            raise InvalidParameter(
                "gains", f"must be (N, {p}) or (N, {p}, 6) for {controller}'s {', '.join(names)}, got {sets.shape}"
            )
    if sets.shape[0] < 1:
        raise InvalidParameter("gains", "must hold at least one gain set")
    if not np.all(np.isfinite(sets)):
        raise InvalidParameter("gains", "must be finite")
    if np.any(sets < 0.0):
        raise InvalidParameter("gains", "must be non-negative")
    return np.ascontiguousarray(sets)


class ControllerForms(NamedTuple):
    """The linear forms of N gain sets: A (N, Pc, n, n), B (N, Pc, n, 6), C (N, Pc, 6, n), D (N, Pc, 6, 6),
    Pc = P for a law that multiplies by a matrix track (computed torque's M_q at each pose), else 1."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray


def controller_forms(scenario, plant: FrozenPlant, sets: np.ndarray) -> ControllerForms:
    """The linear form of each gain set `sets` (N, p, 6) [SI] of the scenario's controller, at the frozen
    poses' samples where its law multiplies by a matrix track (`scenario.tracks_at` the poses' samples)."""
    return _forms(scenario, plant, sets)[0]


def _forms(scenario, plant: FrozenPlant, sets: np.ndarray) -> tuple[ControllerForms, Factored | None]:
    """(`controller_forms`, its factors where the pose enters as a left factor of the command, else None)."""
    definition = declaration(scenario.controller)
    names = definition.gain_names
    matrices = [name for name, track in definition.tracks.items() if len(track.shape) == 2]
    form = scenario.fic_form if definition.forms else ""

    def one(gains, tracks):  # the law run once on affine maps: about 0.5 ms
        return linear_form(
            scenario.controller, dict(zip(names, gains, strict=True)), plant.sample_time, form=form, tracks=tracks
        )

    if not matrices:
        return _stacked([[one(gains, {})] for gains in sets]), None
    # at the frozen poses only: the whole path's tracks cost computed torque some 30 ms, these 20 poses 0.5 ms
    tracks = {name: values for name, values in scenario.tracks_at(plant.indices).items() if name in matrices}
    factored = _factored(one, sets, tracks)
    if factored is not None:
        return factored.forms(), factored
    at_poses = [{name: tracks[name][p] for name in matrices} for p in range(plant.indices.size)]
    return _stacked([[one(gains, t) for t in at_poses] for gains in sets]), None


def _stacked(forms) -> ControllerForms:
    """Linear forms, a list per gain set of one per pose (or one for all), as arrays (N, Pc, ·, ·)."""
    return ControllerForms(
        *(np.array([[getattr(f, part) for f in row] for row in forms]) for part in ("A", "B", "C", "D"))
    )


class Factored(NamedTuple):
    """The forms of a law whose one matrix track M enters only as a left factor of its command, u = M (C x + D e)
    with A, B free of it (computed torque's M_q): base, the forms at M = I (N, 1, ·, ·); left, M at each
    pose (P, 6, 6). The form at pose p is (A, B, M_p C, M_p D) and K_p(z) = M_p K(z): one form per gain
    set instead of one per gain set and pose."""

    base: ControllerForms
    left: np.ndarray

    def forms(self) -> ControllerForms:
        """The forms at every pose, as `controller_forms` gives them: A, B (N, P, ·, ·) views of the base's."""
        A, B, C, D = self.base
        N, P = A.shape[0], self.left.shape[0]
        # the command's matrix as the law multiplies it (x's and e's columns together), pose by pose
        CD = self.left[None] @ np.concatenate([C, D], axis=-1)  # (N, P, 6, n + 6)
        n = C.shape[-1]
        return ControllerForms(
            np.broadcast_to(A, (N, P) + A.shape[2:]),
            np.broadcast_to(B, (N, P) + B.shape[2:]),
            np.ascontiguousarray(CD[..., :n]),
            np.ascontiguousarray(CD[..., n:]),
        )

    def subset(self, rows) -> Factored:
        return Factored(ControllerForms(*(part[rows] for part in self.base)), self.left)


def _factored(one, sets: np.ndarray, matrices: dict) -> Factored | None:
    """The factors of the forms of gain sets `sets` (N, p, 6) where the law's one matrix track (`matrices`:
    name -> (P, 6, 6)) is a left factor of its command, which the first gain set's form at the first pose
    shows (else None, and each pose gets its own forms)."""
    if len(matrices) != 1 or not sets.shape[0]:
        return None
    ((name, left),) = matrices.items()
    base = _stacked([[one(gains, {name: np.eye(6)})] for gains in sets])
    factored = Factored(base, left)
    direct = one(sets[0], {name: left[0]})
    at_first = Factored(ControllerForms(*(part[:1] for part in base)), left[:1]).forms()
    same = all(
        np.allclose(np.asarray(getattr(direct, part)), at_first[i][0, 0], rtol=1e-13, atol=0.0)
        for i, part in enumerate(("A", "B", "C", "D"))
    )
    return factored if same else None


class Loop:
    """The loops of N gain sets at P frozen poses (module docstring); `lag` a = exp(-T_s/T) (0: none),
    `delay` d [samples]."""

    def __init__(
        self, plant: FrozenPlant, forms: ControllerForms, *, lag: float, delay: int, factored: Factored | None = None
    ):
        self.plant, self.forms, self.lag, self.delay = plant, forms, float(lag), int(delay)
        self.count = forms.A.shape[0]
        self.factored = factored  # the forms' factors where the pose is a left factor of the command

    def subset(self, rows) -> Loop:
        """The loops of the gain sets `rows` (indices or a boolean mask over the N) alone."""
        factored = None if self.factored is None else self.factored.subset(rows)
        forms = type(self.forms)(*(part[rows] for part in self.forms))
        return Loop(self.plant, forms, lag=self.lag, delay=self.delay, factored=factored)

    @classmethod
    def of(cls, scenario, plant: FrozenPlant, sets: np.ndarray) -> Loop:
        """The loops of `scenario` (its lag and delay) for gain sets (N, p, 6) at the frozen poses `plant`."""
        lag = lag_factor(scenario.robot, scenario.sample_time)
        forms, factored = _forms(scenario, plant, sets)
        return cls(plant, forms, lag=lag, delay=scenario.delay_samples, factored=factored)

    def closed(self, factor=1.0, extra_delay: int = 0, *, pairs=None) -> np.ndarray:
        """The closed loop's state matrix (N, P, n, n) with the loop gains times `factor` ((N,) or a
        number) and `extra_delay` more samples of delay; with `pairs` (N,) pose indices, gain set i at
        pose pairs[i] only, (N, 1, n, n)."""
        plant, forms = self.plant, self.forms
        Phi, Gamma = plant.Phi, plant.Gamma
        A, B, C, D = forms
        if pairs is not None:
            Phi, Gamma = Phi[pairs][:, None], Gamma[pairs][:, None]
            if A.shape[1] > 1:
                rows = np.arange(A.shape[0])
                A, B, C, D = (part[rows, pairs][:, None] for part in (A, B, C, D))
        N, P = self.count, Phi.shape[-3]
        delay = self.delay + int(extra_delay)
        nc, nw, ny = A.shape[-1], 6 * delay, 6 if self.lag else 0
        n = 12 + nw + nc + ny
        w0, c0, y0 = 12, 12 + nw, 12 + nw + nc
        factor = np.broadcast_to(np.asarray(factor, dtype=float), (N,))[:, None, None, None]
        select = np.zeros((6, n))  # e = -select · X: ψ(k), or the delay line's last block ψ(k - d)
        first = w0 + nw - 6 if delay else 0
        select[np.arange(6), first + np.arange(6)] = 1.0
        U = np.zeros((N, A.shape[1], 6, n))
        U[..., c0 : c0 + nc] = C
        U = factor * (U - D @ select)
        torque = U
        if ny:
            torque = (1.0 - self.lag) * U
            torque[..., y0:] += self.lag * np.eye(6)
        out = np.zeros((N, P, n, n))
        out[:, :, 0:12, 0:12] = Phi
        out[:, :, 0:12, :] += Gamma @ torque
        if delay:
            out[:, :, w0 : w0 + 6, 0:6] = np.eye(6)
            for i in range(1, delay):  # the delay line shifts by one block per sample
                out[:, :, w0 + 6 * i : w0 + 6 * i + 6, w0 + 6 * (i - 1) : w0 + 6 * i] = np.eye(6)
        out[:, :, c0 : c0 + nc, c0 : c0 + nc] = A
        out[:, :, c0 : c0 + nc, :] -= B @ select
        if ny:
            out[:, :, y0:, :] = torque
        return out

    def scalar(self, omega) -> np.ndarray:
        """The lag's and the delay's common factor (1 - a) z/(z - a) · z⁻ᵈ at omega (...) [rad/s] -> (...)."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.plant.sample_time)
        out = z ** (-self.delay)
        if self.lag:
            out = out * (1.0 - self.lag) * z / (z - self.lag)
        return out

    def plant_grid(self, omega) -> np.ndarray:
        """P(e^{jωT_s}) (P, F, 6, 6) at every pose on the grid omega (F,) [rad/s]: no gain in it."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.plant.sample_time)
        return plant_response(self.plant.Phi[:, None], self.plant.Gamma[:, None], z[None, :])

    def response(self, omega, gains=None, poses=None) -> np.ndarray:
        """L(e^{jωT_s}) (M, 6, 6) at points: omega (M,) [rad/s] with `gains` (M,) and `poses` (M,) indices,
        or, with both None, (N, P, F, 6, 6) on the grid omega (F,)."""
        if gains is not None:
            return self.at_points(gains, poses)(omega)
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.plant.sample_time)
        plant = self.plant_grid(omega)  # (P, F, 6, 6)
        K = controller_response(self.forms, z[None, None, :])  # (N, Pc, F, 6, 6)
        return self.scalar(omega)[:, None, None] * (K @ plant[None])

    def at_points(self, gains, poses):
        """L(e^{jωT_s}) at points of fixed gain sets `gains` (M,) and poses `poses` (M,) indices, as a
        function of omega (M,) [rad/s] -> (M, 6, 6): the points' plant and forms taken out once, for a
        refinement that evaluates the same points at many frequencies (the same operations as
        `response`, so the same bits)."""
        Phi, Gamma = self.plant.Phi[poses], self.plant.Gamma[poses] + 0j
        A, B, C, D = self.forms
        pc = poses if A.shape[1] > 1 else np.zeros_like(poses)
        forms = ControllerForms(A[gains, pc], B[gains, pc], C[gains, pc], D[gains, pc])

        def at(omega):
            z = np.exp(1j * np.asarray(omega, dtype=float) * self.plant.sample_time)
            plant = plant_response(Phi, Gamma, z)
            return self.scalar(omega)[:, None, None] * (controller_response(forms, z) @ plant)

        return at


def plant_response(Phi, Gamma, z) -> np.ndarray:
    """P(z) = C_p (zI - Φ)⁻¹ Γ, δψ per δτ [rad/(N·m)]: Phi (..., 12, 12), Gamma (..., 12, 6), z broadcast
    against the leading axes -> (..., 6, 6)."""
    z = np.asarray(z)[..., None, None]
    eye = np.eye(Phi.shape[-1])
    return np.linalg.solve(z * eye - Phi, Gamma + 0j)[..., 0:6, :]


def controller_response(forms: ControllerForms, z) -> np.ndarray:
    """K(z) = C (zI - A)⁻¹ B + D [N·m/rad]: forms' arrays (..., n, ·) broadcast against z -> (..., 6, 6)."""
    A, B, C, D = forms
    zz = np.asarray(z)[..., None, None]
    if A.ndim == 4:  # (N, Pc, n, n) against z (1, 1, F): the grid
        A, B, C, D = A[:, :, None], B[:, :, None], C[:, :, None], D[:, :, None]
    if A.shape[-1] == 0:
        return np.broadcast_to(D + 0j, np.broadcast_shapes(D.shape, zz.shape)).copy()
    X = np.linalg.solve(zz * np.eye(A.shape[-1]) - A, B + 0j)
    return C @ X + D
