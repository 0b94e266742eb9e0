"""The loops' frequency responses on a grid, batched over gain sets × poses × frequencies, and what the
margins read from them: each loop-at-a-time sensitivity's worst disk point, the classical crossovers,
and the multi-loop bound's candidates.

The grid: `GRID_POINTS` frequencies log-spaced from `OMEGA_LOW` to the Nyquist frequency π/T_s.
The plant's response P(e^{jωT_s}) at each pose and frequency holds no gain and is computed once
(`Loop.plant_grid`); each gain set adds its controller's K and the scalar lag and delay. The grid
is made dense near each loop's crossover afterwards, where it matters: each worst disk point is
refined by golden section between its grid neighbours and each chosen crossover by bisection
between the two grid points that bracket it (`sim.margins.report`), evaluating the loop at the
new frequencies (the plant's response there for the one pose concerned).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .disk import frobenius_bound
from .loci import above_one
from .loop import Loop, controller_response, plant_response

__all__ = ["GRID_POINTS", "OMEGA_LOW", "grid", "Sweep", "sweep", "sensitivity", "CHUNK", "LOCI_FROM"]

GRID_POINTS = 200
"""Frequencies of the base grid."""

OMEGA_LOW = 0.1
"""[rad/s] the grid's lowest frequency (0.016 Hz): below it every loop here has |L| ≫ 1."""

CHUNK = 8
"""Gain sets per batch of the sweep (the arrays of a batch stay near 30 MB)."""

LOCI_FROM = 4
"""[samples] the loop-at-a-time estimate of the delay margin from which its characteristic loci are read
(`Sweep.above`): below it the spectral radius with the few more samples is cheaper."""


def grid(sample_time: float, points: int = GRID_POINTS) -> np.ndarray:
    """(F,) [rad/s]: `points` log-spaced frequencies from `OMEGA_LOW` to π/T_s, T_s = sample_time [s]."""
    return np.geomspace(OMEGA_LOW, np.pi / sample_time, points)


def sensitivity(L: np.ndarray) -> np.ndarray:
    """S = (I + L)⁻¹ of L (..., 6, 6)."""
    return np.linalg.inv(np.eye(L.shape[-1]) + L)


class Sweep(NamedTuple):
    """What the grid says, per gain set n, pose p, joint j (F frequencies):

    disk: (N, P, 6) min over the grid of 1/|S_jj - 1/2|; disk_at: (N, P, 6) its grid index;
    gm: (N, 6) the phase crossover nearest 0 dB over the poses, as (pose, grid index i, |log GM|)
    with ω in [ω_i, ω_i+1] (pose -1: none); pm: (N, 6) the gain crossover of least |PM| as (pose, i, |PM|);
    delay: (N,) min over the gain crossovers of PM/ω_c [s] where PM > 0 (inf: none); delay_pose: (N,) its pose;
    multi: (N, P, F) the multi-loop screening bound ‖D (S - I/2) D⁻¹‖_F (`frobenius_bound`);
    above: (N, P, F) how many eigenvalues of L have a modulus above 1 (`sim.margins.loci.above_one`), for
    the gain sets whose delay estimate is at least `LOCI_FROM` samples; -1 for the others."""

    disk: np.ndarray
    disk_at: np.ndarray
    gm: np.ndarray
    pm: np.ndarray
    delay: np.ndarray
    delay_pose: np.ndarray
    multi: np.ndarray
    above: np.ndarray


def _crossings(l: np.ndarray, omega: np.ndarray):
    """Grid intervals of the phase and gain crossovers of l (n, P, F, 6) with interpolated figures."""
    re, im, mag = l.real, l.imag, np.abs(l)
    # the negative real axis crossed between ω_i and ω_i+1
    phase = (im[:, :, :-1] * im[:, :, 1:] <= 0.0) & (re[:, :, :-1] < 0.0) & (re[:, :, 1:] < 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = im[:, :, :-1] / (im[:, :, :-1] - im[:, :, 1:])
        t = np.where(np.isfinite(t), np.clip(t, 0.0, 1.0), 0.0)
        at = mag[:, :, :-1] + t * (mag[:, :, 1:] - mag[:, :, :-1])
        log_gm = np.where(phase, np.abs(np.log(at)), np.inf)
        gain = (mag[:, :, :-1] - 1.0) * (mag[:, :, 1:] - 1.0) <= 0.0
        s = (mag[:, :, :-1] - 1.0) / (mag[:, :, :-1] - mag[:, :, 1:])
        s = np.where(np.isfinite(s), np.clip(s, 0.0, 1.0), 0.0)
    ang = np.angle(l)
    turn = np.angle(np.exp(1j * (ang[:, :, 1:] - ang[:, :, :-1])))  # the phase's step, unwrapped
    pm_deg = np.remainder(np.degrees(ang[:, :, :-1] + s * turn), 360.0) - 180.0
    pm_abs = np.where(gain, np.abs(pm_deg), np.inf)
    w_c = omega[:-1, None] * (omega[1:, None] / omega[:-1, None]) ** s
    delay = np.where(gain & (pm_deg > 0.0), np.radians(pm_deg) / w_c, np.inf)
    return log_gm, pm_abs, delay


def _choose(score: np.ndarray) -> np.ndarray:
    """(n, P, F-1, 6) -> (n, 6, 3): the (pose, interval, score) of least score over poses and intervals."""
    n, P, F1, J = score.shape
    flat = np.moveaxis(score, 3, 1).reshape(n, J, P * F1)
    best = np.argmin(flat, axis=2)
    value = np.take_along_axis(flat, best[..., None], axis=2)[..., 0]
    pose, index = np.divmod(best, F1)
    pose = np.where(np.isfinite(value), pose, -1)
    return np.stack([pose, index, value], axis=-1)


def sweep(loop: Loop, omega: np.ndarray, rows: np.ndarray) -> Sweep:
    """The grid's figures (`Sweep`) for the gain sets `rows` of `loop` on the grid `omega` (F,) [rad/s]."""
    plant = loop.plant_grid(omega)  # (P, F, 6, 6)
    scalar = loop.scalar(omega)  # (F,)
    parts = {name: [] for name in Sweep._fields}
    A, B, C, D = loop.forms
    z = np.exp(1j * omega * loop.plant.sample_time)
    half = 0.5 * np.eye(6)
    free = _GainFree(plant, rows.size)
    for start in range(0, rows.size, CHUNK):
        these = rows[start : start + CHUNK]
        if loop.factored is None:
            K = base = controller_response(type(loop.forms)(A[these], B[these], C[these], D[these]), z[None, None, :])
        else:  # K_p(z) = M_p K(z): the controller's response once per gain set, not per pose
            base = controller_response(loop.factored.subset(these).base, z[None, None, :])  # (n, 1, F, 6, 6)
            K = loop.factored.left[None, :, None] @ base
        L = scalar[:, None, None] * (K @ plant[None])  # (n, P, F, 6, 6)
        S = sensitivity(L)
        diagonal = np.einsum("...ii->...i", S)  # (n, P, F, 6)
        with np.errstate(divide="ignore"):
            alpha = 1.0 / np.abs(diagonal - 0.5)
        parts["disk"].append(alpha.min(axis=2))
        parts["disk_at"].append(alpha.argmin(axis=2))
        log_gm, pm_abs, delay = _crossings(1.0 / diagonal - 1.0, omega)
        parts["gm"].append(_choose(log_gm))
        parts["pm"].append(_choose(pm_abs))
        per_pose = delay.min(axis=(2, 3))  # (n, P)
        parts["delay"].append(per_pose.min(axis=1))
        parts["delay_pose"].append(per_pose.argmin(axis=1))
        parts["multi"].append(frobenius_bound(S - half))
        # the loci where the delay margin may be long: the spectral radius checks it cheaply where it is short
        above = np.full(L.shape[:3], -1, dtype=np.int8)
        long = np.flatnonzero(per_pose.min(axis=1) >= LOCI_FROM * loop.plant.sample_time)
        if long.size:
            above[long] = free.above(loop, omega, base[long], L[long], scalar)
        parts["above"].append(above)
    return Sweep(*(np.concatenate(parts[name]) for name in Sweep._fields))


SAME_JOINTS = 1e-12
"""Relative difference within which the six joints' responses of one gain set count as one k(z): the
count of eigenvalues outside the unit circle then differs from L's own only for an eigenvalue within
about that of the circle, where the loci's refinement finds the same crossing from either side."""


FACTORED_FROM = 4
"""Gain sets swept from which a factored law's counts come through M_q P's eigenvalues: they cost some
40 ms at 20 poses, L's own discs and eigenvalues some 15 ms a gain set."""


class _GainFree:
    """The count of L's eigenvalues outside the unit circle, through the gain-free part of L where the
    controller's response is a scalar k(z) times I (the same law on every joint, with the same gains):
    then L = s k Q with Q = P (or M_q P, a factored law's), and its eigenvalues are s k times Q's,
    which are computed once, on first need, for every pose and frequency. A factored law's k is the
    first joint's: its six joints' responses agree to within `SAME_JOINTS` (rounding)."""

    def __init__(self, plant: np.ndarray, count: int):
        self.plant, self.values = plant, None  # plant: (P, F, 6, 6)
        self.count = count  # the gain sets swept

    def above(self, loop: Loop, omega, base: np.ndarray, L: np.ndarray, scalar: np.ndarray) -> np.ndarray:
        """(n, P, F) int8 for the gain sets of `base` (n, 1, F, 6, 6), the controller's response (its
        factored base for a factored law), and their loops L (n, P, F, 6, 6)."""
        k = base[..., 0, 0]
        diagonal = np.einsum("...ii->...i", base)
        off = base[..., ~np.eye(6, dtype=bool)]
        # the same law on every joint: no coupling at all, and each joint's response the first's up to its
        # rounding (a factored law's six joints are solved together, so they differ in the last bits)
        if np.any(off) or np.any(np.abs(diagonal - k[..., None]) > SAME_JOINTS * np.abs(k[..., None])):
            return above_one(L)
        if self.values is None and loop.factored is not None and self.count < FACTORED_FROM:
            return above_one(L)
        if self.values is None:
            Q = self.plant if loop.factored is None else loop.factored.left[:, None] @ self.plant
            self.values = np.linalg.eigvals(Q)  # (P, F, 6)
        values = (scalar[None, None, :] * k)[..., None] * self.values[None]
        return (np.abs(values) > 1.0).sum(axis=-1).astype(np.int8)


def point_sensitivity(loop: Loop, omega, gains, poses) -> np.ndarray:
    """S (M, 6, 6) at points: omega (M,) [rad/s], gains (M,) and poses (M,) indices."""
    return sensitivity(loop.response(omega, gains, poses))


def point_sensitivities(loop: Loop, gains, poses):
    """`point_sensitivity` of fixed points, gains (M,) and poses (M,) indices, as a function of omega
    (M,) [rad/s] -> S (M, 6, 6), for a refinement's many frequencies (`Loop.at_points`)."""
    response = loop.at_points(gains, poses)
    return lambda omega: sensitivity(response(omega))


__all__ += ["point_sensitivity", "point_sensitivities", "plant_response"]
