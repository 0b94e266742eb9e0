"""The characteristic loci of the loops, where they cross the unit circle: the extra delay at which each
pose's loop first meets -1.

With m more samples of delay the loop is z⁻ᵐ L(z), and its closed loop has a pole on the unit circle
at e^{jωT_s} exactly where an eigenvalue λ of L(e^{jωT_s}) has e^{-jωT_s m} λ = -1: |λ| = 1 and
ωT_s m ≡ ∠λ - π (mod 2π). Follow the winding of det(I + e^{-jωT_s μ} L) over ω in [0, π/T_s] as
the delay μ grows continuously from 0: it changes only where some locus passes through -1, so a
pose's loop, stable without extra delay, stays stable for every whole delay below the least such μ,
τ = min over the loci's unit-circle crossings of ((∠λ - π) mod 2π)/(ωT_s) (the MIMO form of
PM/ω_c). Read from the grid: where Gershgorin's discs of L (by rows, or by columns) lie all outside
or all inside the unit circle, so do its eigenvalues and no locus crosses there; elsewhere the
eigenvalues are computed, each crossing bracketed by the grid points between which the number of
eigenvalues outside changes, and refined by the Illinois form of regula falsi on the k-th least
modulus (a continuous function of ω) in log ω, those crossings only that may give a gain set's least
τ (`PRUNE`; and, once a bracket is narrow, judged again by its ends' delays: `NARROW`). A crossing
between two grid points that leaves the count the same at both is not seen, as the grid's other
margins would not see it.
"""

from __future__ import annotations

import numpy as np

from .loop import Loop

__all__ = ["above_one", "crossing_delays", "TOLERANCE"]

TOLERANCE = 1e-11
"""|Δ log ω| at which a crossing's refinement stops: τ then within about 1e-9 samples."""

PRUNE = 0.25
"""A crossing is refined where the lesser of the delays at its interval's ends is at most (1 + PRUNE)
times a gain set's least greater one, plus a sample: the delay moves little across an interval
of the grid (5 % in ω) unless the phase wraps, which spreads the two ends apart."""


def above_one(L: np.ndarray) -> np.ndarray:
    """How many eigenvalues of L (..., 6, 6) have a modulus above 1, (...) int8: from Gershgorin's discs
    where they settle it, from the eigenvalues elsewhere."""
    magnitude = np.abs(L)
    diagonal = np.einsum("...ii->...i", magnitude)
    by_rows, by_columns = magnitude.sum(axis=-1) - diagonal, magnitude.sum(axis=-2) - diagonal
    outside = np.maximum((diagonal - by_rows).min(axis=-1), (diagonal - by_columns).min(axis=-1)) > 1.0
    inside = np.minimum((diagonal + by_rows).max(axis=-1), (diagonal + by_columns).max(axis=-1)) < 1.0
    out = np.where(outside, L.shape[-1], 0).astype(np.int8)
    band = ~(outside | inside)
    if np.any(band):
        out[band] = (np.abs(np.linalg.eigvals(L[band])) > 1.0).sum(axis=-1)
    return out


def _kth(loop: Loop, log_omega, gains, poses, k) -> np.ndarray:
    """The eigenvalue of L of k-th least modulus at points (M,) each -> (M,) complex."""
    values = np.linalg.eigvals(loop.response(np.exp(log_omega), gains, poses))
    order = np.argsort(np.abs(values), axis=-1)
    return values[np.arange(k.size), order[np.arange(k.size), k]]


def _ends(loop: Loop, omega, rows, set_, pose, index, k) -> tuple[np.ndarray, np.ndarray]:
    """(`_kth` at log ω_index, at log ω_index+1) (M,) complex each, for crossings (M,) of the gain sets
    `rows[set_]` at poses `pose` between the grid's points `index` and `index` + 1 of omega (F,) [rad/s]:
    each grid point's eigenvalues computed once, however many loci cross beside it (computed torque's
    six cross in the same interval), the same numbers as one computation per crossing."""
    P, F = loop.plant.Phi.shape[0], omega.size
    point = np.concatenate([index, index + 1])
    key = (np.tile(set_, 2) * P + np.tile(pose, 2)) * F + point
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    log_omega = np.log(omega[point[first]])
    values = np.linalg.eigvals(loop.response(np.exp(log_omega), rows[np.tile(set_, 2)[first]], np.tile(pose, 2)[first]))
    order = np.argsort(np.abs(values), axis=-1)
    picked = values[inverse, order[inverse, np.tile(k, 2)]]
    return picked[: set_.size], picked[set_.size :]


def _delay(value, log_omega, sample_time: float):
    """The least μ ≥ 0 [samples] with e^{-jωT_s μ} λ = -1 for eigenvalue(s) λ at log ω."""
    return np.remainder(np.angle(value) - np.pi, 2.0 * np.pi) / (np.exp(log_omega) * sample_time)


NARROW = 1e-4
"""|Δ log ω| (0.01 % in ω) from which a crossing's bracket counts as narrow: across it the delay moves
by about the difference of its ends' delays, its second order far below `SLACK`."""

SLACK = 1e-3
"""[samples] a narrow crossing is refined on while the lesser of its ends' delays, less their difference,
is within this of a gain set's least greater one plus its difference (far above the `LOCI_SLACK` of
1e-6 samples within which `sim.margins.stability.delay_margin` reads a pose's τ)."""


def _narrowed(n: int, set_, a, b, delay_a, delay_b) -> np.ndarray:
    """Which crossings (M,) are refined on: all but those whose bracket [a, b] (log ω) is narrower than
    `NARROW` and whose delay, judged by its ends' delays delay_a and delay_b (M,) [samples] give or take
    their difference, is more than `SLACK` above another narrow crossing's of the same gain set (of the
    n): such a crossing is not its gain set's least, nor within `SLACK` of it. Each crossing kept is
    refined as it would be alone, so the least τ is the same number as with every crossing refined."""
    narrow = np.abs(b - a) <= NARROW
    spread = np.abs(delay_a - delay_b)
    least = np.full(n, np.inf)
    np.minimum.at(least, set_[narrow], np.maximum(delay_a, delay_b)[narrow] + spread[narrow])
    return ~(narrow & (np.minimum(delay_a, delay_b) - spread > least[set_] + SLACK))


def crossing_delays(
    loop: Loop, omega: np.ndarray, rows: np.ndarray, above: np.ndarray, *, prune: bool = True
) -> np.ndarray:
    """τ (len(rows), P) [samples]: per gain set of `rows` and pose, the least extra delay μ at which a
    locus meets -1 (module docstring); inf where no locus crosses the unit circle on the grid, NaN for
    the gain sets whose count is not given. With `prune`, only the crossings that may give a gain set's
    least τ are refined (`PRUNE`, `NARROW`), and a pose none of whose crossings may has inf.

    omega: (F,) [rad/s] the grid; above: (len(rows), P, F) the count of eigenvalues outside the unit
    circle at each grid point (`above_one`), -1 where not counted."""
    n, P, F = above.shape
    out = np.full((n, P), np.inf)
    out[np.any(above < 0, axis=(1, 2))] = np.nan
    first, second = above[:, :, :-1].astype(int), above[:, :, 1:].astype(int)
    changed = np.nonzero((first != second) & (first >= 0) & (second >= 0))
    if not changed[0].size:
        return out
    # each sorted index k whose modulus crosses 1 in the interval: the count outside goes from c to c'
    low = 6 - np.maximum(first[changed], second[changed])
    high = 6 - np.minimum(first[changed], second[changed])
    repeat = high - low
    set_, pose, index = (np.repeat(part, repeat) for part in changed)
    k = np.concatenate([np.arange(a, b) for a, b in zip(low, high, strict=True)])
    T = loop.plant.sample_time
    a, b = np.log(omega[index]), np.log(omega[index + 1])
    at_a, at_b = _ends(loop, omega, rows, set_, pose, index, k)
    # refined: the crossings that may be a gain set's least, judged by the delays at the interval's ends
    # (a phase that wraps within the interval spreads them apart, and so keeps its crossing)
    ends = np.stack([_delay(at_a, a, T), _delay(at_b, b, T)])
    nearer, farther = ends.min(axis=0), ends.max(axis=0)
    least = np.full(n, np.inf)
    np.minimum.at(least, set_, farther)
    kept = np.flatnonzero(nearer <= (1.0 + PRUNE) * least[set_] + 1.0) if prune else np.arange(set_.size)
    set_, pose, k, a, b = set_[kept], pose[kept], k[kept], a[kept], b[kept]
    va, vb = at_a[kept], at_b[kept]  # the eigenvalue at each end, for the delays there
    fa, fb = np.abs(va) - 1.0, np.abs(vb) - 1.0
    gains = rows[set_]
    side = np.zeros(a.shape, dtype=int)
    for _ in range(100):
        if prune:
            alive = _narrowed(n, set_, a, b, _delay(va, a, T), _delay(vb, b, T))
            set_, pose, k, a, b, va, vb, fa, fb, side = (x[alive] for x in (set_, pose, k, a, b, va, vb, fa, fb, side))
            gains = rows[set_]
        open_ = np.abs(b - a) > TOLERANCE
        if not np.any(open_):
            break
        at = np.flatnonzero(open_)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = (a[at] * fb[at] - b[at] * fa[at]) / (fb[at] - fa[at])
        c = np.where(
            np.isfinite(c), np.clip(c, np.minimum(a[at], b[at]), np.maximum(a[at], b[at])), 0.5 * (a[at] + b[at])
        )
        vc = _kth(loop, c, gains[at], pose[at], k[at])
        fc = np.abs(vc) - 1.0
        on = fc == 0.0
        hit = at[on]  # on the circle: both ends there
        a[hit], b[hit], va[hit], vb[hit] = c[on], c[on], vc[on], vc[on]
        same = np.sign(fc) == np.sign(fa[at])
        # Illinois: halve the weight of the end that stays, so that the root is approached from both sides
        keep_b, keep_a = same & (side[at] == 1), ~same & (side[at] == -1)
        fb[at[keep_b]] /= 2.0
        fa[at[keep_a]] /= 2.0
        a[at[same]], fa[at[same]], va[at[same]] = c[same], fc[same], vc[same]
        b[at[~same]], fb[at[~same]], vb[at[~same]] = c[~same], fc[~same], vc[~same]
        side[at] = np.where(same, 1, -1)
    crossing = 0.5 * (a + b)
    values = np.linalg.eigvals(loop.response(np.exp(crossing), gains, pose))  # (M, 6)
    on_circle = np.argmin(np.abs(np.abs(values) - 1.0), axis=-1)
    delay = _delay(values[np.arange(values.shape[0]), on_circle], crossing, T)
    np.minimum.at(out, (set_, pose), delay)
    return out
