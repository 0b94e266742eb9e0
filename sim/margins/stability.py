"""Stability of the linearised loops: the spectral radius, the loop-gain factor range [k_min, k_max] and
the delay margin, each over every frozen pose.

A frequency-grid margin says nothing of an unstable loop, so the spectral radius of the closed
loop's state matrix (`Loop.closed`) is checked first. The factor range and the delay margin are
found on the spectral radius itself, not on a frequency plot: k_max is the root of
max_poses ρ(k) = 1 above k = 1 (and k_min below it), bracketed by doubling (halving) and refined
by the Illinois form of regula falsi in log k; the delay margin is the largest whole number of
extra samples m such that the loop with m more samples of delay is still stable at every pose:
⌈min τ⌉ - 1 from the characteristic loci (`sim.margins.loci`), confirmed by the spectral radius
with m + 1 at the pose of min τ, or else stepped from the estimate that the loop-at-a-time phase
margins give (Δ = PM/ω_c), on the premise that a loop a delay destabilises stays unstable with a
longer one.
"""

from __future__ import annotations

import numpy as np

from .eigen import spectral_radii
from .loop import Loop

__all__ = ["spectral_radius", "factor_range", "delay_margin", "FACTOR_LIMITS", "MAX_EXTRA_DELAY"]

FACTOR_LIMITS = (1e-6, 1e4)
"""The loop-gain factors searched: a loop still stable at 1e4 has k_max = inf; at 1e-6, k_min = 0."""

MAX_EXTRA_DELAY = 200
"""Most extra samples of delay tried: a loop that tolerates more reports this many."""

TOLERANCE = 1e-9
"""Relative width in k at which the factor's root stops (|Δ log k| ≤ this)."""


def spectral_radius(loop: Loop, factor=1.0, extra_delay: int = 0, *, pairs=None) -> np.ndarray:
    """ρ of the closed loop (N, P) for loop-gain factor(s) `factor` ((N,) or a number) and `extra_delay`
    samples; with `pairs` (N,) pose indices, (N, 1) at each gain set's own pose."""
    return spectral_radii(loop.closed(factor, extra_delay, pairs=pairs))  # numpy's eigenvalues, without the GIL


def _subset(loop: Loop, rows: np.ndarray) -> Loop:
    return loop.subset(rows)


def _worst(loop: Loop, factor: np.ndarray, rows: np.ndarray, pairs=None) -> tuple[np.ndarray, np.ndarray]:
    """(max over poses of ρ - 1, the pose of it) for gain sets `rows` at factors `factor` (len(rows),),
    over every pose or, with `pairs`, each at its own pose."""
    rho = spectral_radius(_subset(loop, rows), factor, pairs=pairs)
    at = np.argmax(rho, axis=1)
    return rho.max(axis=1) - 1.0, (at if pairs is None else pairs)


def _illinois(loop, rows, a, fa, b, fb, pairs=None):
    """The root in log k of the worst ρ - 1 between a (f < 0) and b (f ≥ 0), (len(rows),) each."""
    side = np.zeros(rows.shape, dtype=int)
    for _ in range(60):
        open_ = np.abs(b - a) > TOLERANCE
        if not np.any(open_):
            break
        c = np.where(open_, (a * fb - b * fa) / (fb - fa), a)
        c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
        index = np.flatnonzero(open_)
        fc = np.zeros(c.shape)
        fc[index] = _worst(loop, np.exp(c[index]), rows[index], None if pairs is None else pairs[index])[0]
        stable = open_ & (fc < 0.0)
        unstable = open_ & ~stable
        # Illinois: halve the weight of the end that stays, so that the root is approached from both sides
        fb = np.where(stable & (side == 1), fb / 2.0, fb)
        fa = np.where(unstable & (side == -1), fa / 2.0, fa)
        a, fa = np.where(stable, c, a), np.where(stable, fc, fa)
        b, fb = np.where(unstable, c, b), np.where(unstable, fc, fb)
        side = np.where(stable, 1, np.where(unstable, -1, side))
    return a, b


def _boundary(loop: Loop, rows: np.ndarray, step: float, limit: float) -> np.ndarray:
    """For each gain set of `rows` (stable at k = 1): the factor beyond 1 in the direction `step` (2: up,
    0.5: down) where the loop turns unstable, or `limit` where it is still stable there.

    Bracketed at every pose; refined at the pose that was unstable first (each gain set its own),
    then checked just inside the root at every pose, and refined at every pose where that fails."""
    out = np.full(rows.shape, limit)
    inside, f_inside = np.zeros(rows.shape), np.full(rows.shape, -1.0)
    outside, f_outside = np.full(rows.shape, np.nan), np.full(rows.shape, np.nan)
    pose = np.zeros(rows.shape, dtype=int)
    todo = np.arange(rows.size)
    k = np.ones(rows.shape)
    while todo.size:
        k[todo] = k[todo] * step
        past = (k[todo] > limit) if step > 1 else (k[todo] < limit)
        todo = todo[~past]
        if not todo.size:
            break
        f, at = _worst(loop, k[todo], rows[todo])
        unstable = f >= 0.0
        hit, miss = todo[unstable], todo[~unstable]
        outside[hit], f_outside[hit], pose[hit] = np.log(k[hit]), f[unstable], at[unstable]
        inside[miss], f_inside[miss] = np.log(k[miss]), f[~unstable]
        todo = miss
    found = np.flatnonzero(np.isfinite(outside))
    if not found.size:
        return out
    # at the first unstable pose alone, f there differs from the worst over poses: take it afresh
    f_in = _worst(loop, np.exp(inside[found]), rows[found], pose[found])[0]
    a, b = _illinois(loop, rows[found], inside[found], f_in, outside[found], f_outside[found], pose[found])
    check = _worst(loop, np.exp(a), rows[found])[0]
    wrong = check >= 0.0  # another pose turns unstable first: refine over every pose
    if np.any(wrong):
        w = found[wrong]
        f_w = _worst(loop, np.exp(inside[w]), rows[w])[0]
        a[wrong], b[wrong] = _illinois(loop, rows[w], inside[w], f_w, outside[w], f_outside[w])
    out[found] = np.exp(0.5 * (a + b))
    return out


def factor_range(loop: Loop, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k_min, k_max) (len(rows),) of the gain sets `rows`, each stable at k = 1: k_min = 0 where the loop
    is still stable at `FACTOR_LIMITS[0]`, k_max = inf where it is still stable at `FACTOR_LIMITS[1]`."""
    low = _boundary(loop, rows, 0.5, FACTOR_LIMITS[0])
    high = _boundary(loop, rows, 2.0, FACTOR_LIMITS[1])
    return np.where(low <= FACTOR_LIMITS[0], 0.0, low), np.where(high >= FACTOR_LIMITS[1], np.inf, high)


def _stable_with(loop: Loop, rows: np.ndarray, extra: np.ndarray, pairs=None) -> np.ndarray:
    """Whether each gain set of `rows` is stable with `extra` (len(rows),) more samples: at every pose, or
    with `pairs` at its own pose."""
    out = np.ones(rows.shape, dtype=bool)
    for m in np.unique(extra):  # one closed-loop size per delay
        these = np.flatnonzero(extra == m)
        own = None if pairs is None else pairs[these]
        out[these] = spectral_radius(_subset(loop, rows[these]), 1.0, int(m), pairs=own).max(axis=1) < 1.0
    return out


def _step(loop: Loop, rows: np.ndarray, m: np.ndarray, pairs=None, *, down_only: bool = False) -> np.ndarray:
    """From m (len(rows),): the largest extra delay with every smaller one stable, stepping one sample
    at a time up from a stable m or down from an unstable one; `down_only`: a stable m is the answer
    (the delay above it is known unstable)."""
    m = m.copy()
    going_up = _stable_with(loop, rows, m, pairs)
    result = np.zeros(rows.shape, dtype=int)
    todo = np.arange(rows.size)
    if down_only:
        result[going_up] = m[going_up]
        todo = todo[~going_up]
    while todo.size:
        up = going_up[todo]
        trial = np.where(up, m[todo] + 1, m[todo] - 1)
        capped = up & (trial > MAX_EXTRA_DELAY)
        result[todo[capped]] = MAX_EXTRA_DELAY
        todo, trial, up = todo[~capped], trial[~capped], up[~capped]
        if not todo.size:
            break
        ok = _stable_with(loop, rows[todo], trial, None if pairs is None else pairs[todo])
        finished = up != ok
        result[todo[finished & up]] = m[todo[finished & up]]
        result[todo[finished & ~up]] = trial[finished & ~up]
        m[todo] = trial
        todo = todo[~finished]
    return result


def _unstable_poses(loop: Loop, rows: np.ndarray, extra: np.ndarray) -> np.ndarray:
    """(len(rows), P) whether each gain set of `rows` (each stable with no extra delay, at every pose) is
    unstable with `extra` (len(rows),) more samples, at each pose."""
    P = loop.plant.Phi.shape[0]
    out = np.zeros((rows.size, P), dtype=bool)
    for m in np.unique(extra[extra > 0]):  # one closed-loop size per delay; with none, each is stable
        these = np.flatnonzero(extra == m)
        out[these] = ~(spectral_radius(_subset(loop, rows[these]), 1.0, int(m)) < 1.0)
    return out


def _step_down(loop: Loop, rows: np.ndarray, m: np.ndarray, unstable: np.ndarray) -> np.ndarray:
    """The largest extra delay below m (len(rows),) with every pose stable, for gain sets `rows` each
    unstable at m at the poses `unstable` (len(rows), P).

    Each pose unstable at m is stepped down alone to its largest stable delay below m; the least of
    those, m*, is then checked at every pose, and the poses unstable there are stepped down from m*
    in turn. Every delay between m* and m leaves the pose of m* unstable, so this is the first delay
    stepping down from m at which every pose is stable, found with one eigenvalue check of every pose
    per round instead of one per delay."""
    m = m.copy()
    todo = np.arange(rows.size)
    while todo.size:
        gain, pose = np.nonzero(unstable[todo])
        start = m[todo][gain]
        stable = _step(loop, rows[todo][gain], start - 1, pose, down_only=True)
        least = np.full(todo.size, np.iinfo(int).max)
        np.minimum.at(least, gain, stable)
        m[todo] = least
        unstable = _unstable_poses(loop, rows[todo], m[todo])
        again = unstable.any(axis=1)
        todo, unstable = todo[again], unstable[again]
    return m


def delay_margin(loop: Loop, rows: np.ndarray, estimate: np.ndarray, pose: np.ndarray, tau=None) -> np.ndarray:
    """The extra samples of delay each gain set of `rows` (stable with none) tolerates, (len(rows),) int.

    With `tau` (len(rows), P) [samples], each pose's least delay at which a characteristic locus meets -1
    (`sim.margins.loci.crossing_delays`; NaN: not read, for that gain set): every pose is stable with
    every whole delay below its τ, so the margin is m = ⌈min τ⌉ - 1, confirmed by the spectral radius at
    m + 1 at the pose of min τ (unstable) and at m at any pose whose τ is within `LOCI_SLACK` of m
    (stable). Where that fails, or without `tau`: stepped from `estimate` (len(rows),) [samples] at the
    pose `pose` (len(rows),) the estimate came from, then checked at every pose and, where that fails,
    stepped down to the first delay at which every pose is stable (`_step_down`)."""
    m = np.zeros(rows.shape, dtype=int)
    todo = np.ones(rows.shape, dtype=bool)
    if tau is not None:
        read = ~np.any(np.isnan(tau), axis=1)  # a gain set whose loci were not read is stepped
        least = np.where(read, tau.min(axis=1), np.inf)
        m = np.where(np.isfinite(least), np.clip(np.ceil(least) - 1, 0, MAX_EXTRA_DELAY), MAX_EXTRA_DELAY).astype(int)
        limiting = np.argmin(tau, axis=1)
        room = read & (m < MAX_EXTRA_DELAY)
        confirmed = read.copy()
        if np.any(room):
            at = np.flatnonzero(room)
            confirmed[at] = ~_stable_with(loop, rows[at], m[at] + 1, limiting[at])
        close = np.nonzero(read[:, None] & (tau < m[:, None] + LOCI_SLACK) & (m[:, None] > 0))
        if close[0].size:
            fine = _stable_with(loop, rows[close[0]], m[close[0]], close[1])
            np.logical_and.at(confirmed, close[0], fine)
        todo = ~confirmed
    if np.any(todo):
        m[todo] = _stepped(loop, rows[todo], estimate[todo], pose[todo])
    return m


LOCI_SLACK = 1e-6
"""[samples] a pose whose τ is this close above the margin m is checked at m by its spectral radius."""


def _stepped(loop: Loop, rows: np.ndarray, estimate: np.ndarray, pose: np.ndarray) -> np.ndarray:
    start = np.where(np.isfinite(estimate), np.clip(np.floor(estimate), 0, MAX_EXTRA_DELAY), MAX_EXTRA_DELAY)
    m = _step(loop, rows, start.astype(int), pose)
    unstable = _unstable_poses(loop, rows, m)
    wrong = unstable.any(axis=1)
    if np.any(wrong):
        m[wrong] = _step_down(loop, rows[wrong], m[wrong], unstable[wrong])
    return m
