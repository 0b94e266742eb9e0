"""`loop_margins`: the stability margins of gain sets on a scenario's linearised loops, as JSON-ready dicts.

For each gain set: the closed loop's spectral radius at every frozen pose (stable iff < 1 at all of
them; an unstable loop gets no margins), then the loop-at-a-time disk margins and the classical
margins per joint, worst over the poses, with the pose's time; the multi-loop bound; the loop-gain
factor range and the delay margin (`sim.margins.stability`). docs/model.md, "Stability margins".
"""

from __future__ import annotations

import numpy as np
from threadpoolctl import ThreadpoolController

from ..controllers.registry import controller as declaration
from ..errors import InvalidParameter
from ..names import MAX_MARGIN_DELAY_SAMPLES
from ..threads import ThreadPool
from .disk import disk_gain_db, disk_phase_deg, golden_minimum, mu_descended, mu_polished
from .frequency import grid, point_sensitivities, point_sensitivity, sweep
from .linearise import frozen_plant
from .loci import crossing_delays
from .loop import Loop, gain_sets
from .stability import delay_margin, factor_range, spectral_radius

__all__ = ["loop_margins", "METHOD", "MAX_DELAY_SAMPLES", "prepare"]

METHOD = "batched-frequency-grid v1"
"""Names the computation: a change of what the margins mean or how they are found changes it."""

MAX_DELAY_SAMPLES = MAX_MARGIN_DELAY_SAMPLES
"""The longest measurement delay [samples] whose loops are linearised here (`sim.names`)."""

MULTI_CANDIDATES = 8
"""Grid points per gain set whose multi-loop bound is computed exactly in each round."""

_BLAS = ThreadpoolController()
"""The BLAS the process has loaded (numpy's, scipy's): held to one thread while the margins compute.
Their small matrices gain nothing from BLAS threads, and on two cores that are busy (a worker per
core, or the stability module's own two threads) the threads' spinning made eigenvalues of 180-state
matrices ten times slower."""

_BESIDE = ThreadPool(1, "margins")
"""The thread the factor range runs in beside the sweep (`_margins`)."""

MULTI_ROUNDS = 3
"""Rounds of candidates at most: the screening bound is loose (up to √6), so proving the grid's
maximum can take hundreds of points where the loop's sensitivity has a broad peak."""


def prepare(robot, scenario, controller: str, gains, pose_step: float):
    """(scenario, plant, loop, sets): the scenario with `robot` and `controller`, its frozen plant every
    `pose_step` [s] and the loops of the gain sets (`gain_sets`)."""
    changes = {}
    if robot is not None and robot is not scenario.robot:
        changes["robot"] = robot
    if controller != scenario.controller:
        declaration(controller)
        changes["controller"] = controller
    if changes:
        scenario = scenario.replace(**changes)
    if scenario.delay_samples > MAX_DELAY_SAMPLES:
        raise InvalidParameter(
            "delay_samples",
            f"the margins are computed for a measurement delay of at most {MAX_DELAY_SAMPLES} samples, "
            f"got {scenario.delay_samples}",
        )
    sets = gain_sets(scenario.controller, gains)
    plant = frozen_plant(scenario, pose_step)
    return scenario, plant, Loop.of(scenario, plant, sets), sets


def _finite(value):
    value = float(value)
    return value if np.isfinite(value) else None


def _refined_disk(loop: Loop, omega, rows, swept):
    """Per gain set of `rows` and joint: (α, pose) refined between the grid neighbours of its worst point."""
    n, P, J = swept.disk.shape
    pose = np.argmin(swept.disk, axis=1)  # (n, 6)
    index = np.take_along_axis(swept.disk_at, pose[:, None, :], axis=1)[:, 0]
    grid_alpha = np.take_along_axis(swept.disk, pose[:, None, :], axis=1)[:, 0]
    lo = np.log(omega[np.maximum(index - 1, 0)]).ravel()
    hi = np.log(omega[np.minimum(index + 1, omega.size - 1)]).ravel()
    gains = np.repeat(rows, J)
    poses, joints = pose.ravel(), np.tile(np.arange(J), n)

    at = point_sensitivities(loop, gains, poses)

    def alpha(log_omega):
        S = at(np.exp(log_omega))
        return 1.0 / np.abs(S[np.arange(S.shape[0]), joints, joints] - 0.5)

    _, refined = golden_minimum(alpha, lo, hi)
    return np.minimum(refined.reshape(n, J), grid_alpha), pose


def _refined_crossings(loop: Loop, omega, rows, gm, pm):
    """The chosen crossovers of each gain set and joint refined by bisection, the phase crossovers `gm` and
    the gain crossovers `pm` ((n, 6, 3) each, `Sweep.gm`, `Sweep.pm`) in one loop over both: (GM [dB], PM
    [deg]), (n, 6) each, inf where there is none. Each point's bisection is its own (a point whose ends
    no longer move stays where it is while the others go on), so the two kinds share the calls alone."""
    n, J, _ = gm.shape
    chosen = np.concatenate([gm, pm])  # (2n, 6, 3): the phase crossovers, then the gain crossovers
    pose, index = chosen[..., 0].astype(int), chosen[..., 1].astype(int)
    found = pose >= 0
    out = np.full((2 * n, J), np.inf)
    if not np.any(found):
        return out[:n], out[n:]
    gains = np.tile(np.repeat(rows, J).reshape(n, J), (2, 1))[found]
    phase = np.repeat(np.arange(2 * n) < n, J).reshape(2 * n, J)[found]  # the points refined for the GM
    poses, joints, index = pose[found], np.broadcast_to(np.arange(J), (2 * n, J))[found], index[found]

    at = point_sensitivities(loop, gains, poses)

    def loop_at(w):
        S = at(w)
        return 1.0 / S[np.arange(S.shape[0]), joints, joints] - 1.0

    def measure(l):
        return np.where(phase, l.imag, np.abs(l) - 1.0)

    a, b = np.log(omega[index]), np.log(omega[index + 1])
    fa = measure(loop_at(np.exp(a)))
    for _ in range(60):
        c = 0.5 * (a + b)
        fc = measure(loop_at(np.exp(c)))
        same = np.sign(fc) == np.sign(fa)
        moved_a, moved_b = np.where(same, c, a), np.where(same, b, c)
        # ends that no longer move (the midpoint rounds to one of them) stay where they are: stop there
        if np.array_equal(moved_a, a) and np.array_equal(moved_b, b):
            break
        a, fa, b = moved_a, np.where(same, fc, fa), moved_b
    l = loop_at(np.exp(0.5 * (a + b)))
    with np.errstate(divide="ignore"):
        gain_margin = -20.0 * np.log10(np.abs(l))
    phase_margin = np.remainder(np.degrees(np.angle(l)), 360.0) - 180.0
    out[found] = np.where(phase, gain_margin, phase_margin)
    return out[:n], out[n:]


def _multiloop(loop: Loop, omega, rows, screen):
    """1/max of μ's upper bound over the grid points of the `MULTI_ROUNDS` × `MULTI_CANDIDATES` largest
    screening bounds of each gain set of `rows` (fewer where the exact maximum already reaches every
    bound left, which proves it the grid's)."""
    n, P, F = screen.shape
    flat = screen.reshape(n, P * F)
    order = np.argsort(-flat, axis=1)
    best = np.zeros(n)
    worst = np.zeros((n, 6, 6), dtype=complex)  # S - I/2 at each gain set's largest bound so far
    ends = np.zeros((n, 6))  # log D where its descent ended: the polish starts from there
    todo = np.arange(n)
    for taken in range(0, min(P * F, MULTI_ROUNDS * MULTI_CANDIDATES), MULTI_CANDIDATES):
        picks = order[todo, taken : taken + MULTI_CANDIDATES]
        pose, index = np.divmod(picks, F)
        S = point_sensitivity(loop, omega[index].ravel(), np.repeat(rows[todo], picks.shape[1]), pose.ravel())
        M = S - 0.5 * np.eye(6)
        # only each gain set's largest matters, which is at least the spectral radius of each of its
        # candidates (μ's lower bound) and its largest of the rounds before: a descent below both stops
        radius = np.abs(np.linalg.eigvals(M)).max(axis=-1).reshape(picks.shape).max(axis=1)
        floor = np.maximum(best[todo], radius * (1.0 - 1e-12))
        mu, x = mu_descended(M, floor=np.repeat(floor, picks.shape[1]))
        mu, x = mu.reshape(picks.shape), x.reshape(picks.shape + (6,))
        top = np.argmax(mu, axis=1)
        larger = mu[np.arange(todo.size), top] > best[todo]
        rows_larger = todo[larger]
        ends[rows_larger] = x[larger, top[larger]]
        worst[rows_larger] = M.reshape(picks.shape + (6, 6))[larger, top[larger]]
        best[todo] = np.maximum(best[todo], mu.max(axis=1))
        following = taken + picks.shape[1]
        if following >= P * F:
            break
        todo = todo[flat[todo, order[todo, following]] > best[todo]]
        if not todo.size:
            break
    return 1.0 / np.minimum(best, mu_polished(worst, ends))


def loop_margins(robot, scenario, controller: str, gains, *, pose_step: float = 0.1) -> list[dict]:
    """The margins of each gain set on the linearised loops of `scenario` with `robot` (None: the
    scenario's) and `controller`, frozen every `pose_step` [s] along its reference.

    gains: (N, p) or (p,) [SI] one value per gain in the controller's gain order, (N, p, 6) per joint,
    or a mapping name -> (N, 6) as the engines take them (`sim.margins.loop.gain_sets`). Returns N
    dicts of plain floats, ints, lists and None (an infinite margin is None), SI except the fields
    named _db and _deg: disk_margin (α, worst over joints and poses), disk_gain_margin_db,
    disk_phase_margin_deg, worst_time [s] (the pose of the worst α; of the largest spectral radius if
    unstable), per_joint (six dicts: joint, disk_margin, disk_gain_margin_db, disk_phase_margin_deg,
    gain_margin_db, phase_margin_deg), multiloop_disk_margin (the D-scaled μ bound's lower bound of
    the multi-loop disk margin), gain_factor_range [k_min, k_max], delay_margin_samples,
    spectral_radius_max, stable, method. An unstable loop has its margins None.
    """
    with _BLAS.limit(limits=1, user_api="blas"):
        return _margins(*prepare(robot, scenario, controller, gains, pose_step))


def _margins(scenario, plant, loop, sets) -> list[dict]:
    N = sets.shape[0]
    rho = spectral_radius(loop)  # (N, P)
    stable = rho.max(axis=1) < 1.0
    rows = np.flatnonzero(stable)
    out = []
    for n in range(N):
        out.append(
            {
                "disk_margin": None,
                "disk_gain_margin_db": None,
                "disk_phase_margin_deg": None,
                "worst_time": float(plant.times[int(np.argmax(rho[n]))]),
                "per_joint": None,
                "multiloop_disk_margin": None,
                "gain_factor_range": None,
                "delay_margin_samples": None,
                "spectral_radius_max": float(rho[n].max()),
                "stable": bool(stable[n]),
                "method": METHOD,
            }
        )
    if not rows.size:
        return out
    # the factor range reads only the closed loop's eigenvalues: it runs beside the frequency sweep
    # (LAPACK and numpy's batched kernels release the GIL), so a job's end waits for the longer of the two
    factors = _BESIDE.submit(factor_range, loop, rows)
    omega = grid(plant.sample_time)
    swept = sweep(loop, omega, rows)
    alpha, pose = _refined_disk(loop, omega, rows, swept)
    gm, pm = _refined_crossings(loop, omega, rows, swept.gm, swept.pm)
    multi = _multiloop(loop, omega, rows, swept.multi)
    k_min, k_max = factors.result()
    tau = crossing_delays(loop, omega, rows, swept.above)
    delays = delay_margin(loop, rows, swept.delay / plant.sample_time, swept.delay_pose, tau)
    for i, n in enumerate(rows):
        worst = int(np.argmin(alpha[i]))
        joints = [
            {
                "joint": j,
                "disk_margin": float(alpha[i, j]),
                "disk_gain_margin_db": _finite(disk_gain_db(alpha[i, j])),
                "disk_phase_margin_deg": float(disk_phase_deg(alpha[i, j])),
                "gain_margin_db": _finite(gm[i, j]),
                "phase_margin_deg": _finite(pm[i, j]),
            }
            for j in range(6)
        ]
        out[n].update(
            disk_margin=float(alpha[i, worst]),
            disk_gain_margin_db=_finite(disk_gain_db(alpha[i, worst])),
            disk_phase_margin_deg=float(disk_phase_deg(alpha[i, worst])),
            worst_time=float(plant.times[pose[i, worst]]),
            per_joint=joints,
            multiloop_disk_margin=float(min(multi[i], alpha[i, worst])),
            gain_factor_range=[float(k_min[i]), _finite(k_max[i])],
            delay_margin_samples=int(delays[i]),
        )
    return out
