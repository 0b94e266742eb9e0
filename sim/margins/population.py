"""A population's disk margin against a threshold, for a tuning constraint: cheap for most gain sets and
never above what `loop_margins` reports.

`loop_margins` gives a gain set whose loop is stable at every frozen pose the disk margin α, the least
over the joints of the smaller of the grid's minimum and of a golden-section refinement between the
grid neighbours of that joint's grid minimum (`sim.margins.report`); an unstable one gets none.
`PopulationMargins.bound` takes a whole population and a threshold α_req through three stages, each
only for the gain sets still at or above α_req:

1. the grid: α_grid, the least 1/|S_jj - 1/2| over the poses, the grid's frequencies and the joints.
   loop_margins' α is at most α_grid, so α_grid < α_req proves it below α_req.
2. the refinement: each joint's grid minimum refined as loop_margins refines it (the same loop, the
   same golden section on the same interval), at every (pose, frequency) within `TIE` of that
   minimum, so that a rounding difference cannot have loop_margins refine elsewhere; the bound
   (1 - TIE) min(α_grid, refined) is at most loop_margins' α. The points to refine are picked from
   stage 1's sweep, not from a second one; for a shared layout, S_jj at a point is the push-through
   form of the same sensitivity (`PopulationMargins._point_alpha`), which differs from
   loop_margins' inversion by rounding only (about 1e-14 relative on the default job's
   populations, far inside `TIE`).
3. stability: the closed loop's spectral radius at every pose (loop_margins' own computation on the
   same forms); an unstable loop's bound is 0. For a shared layout, Gershgorin's discs in the plant's
   modes prove most poses' loops stable without their eigenvalues (`sim.margins.bound_stability`);
   the eigenvalues are computed at the poses they do not. The discs are computed for every gain set
   the grid passed, on numba's other threads beside the refinement and then on all (`_Discs`): the
   refinement decides few, and its serial Python and kernel leave the second core idle otherwise.

So a bound at or above α_req is a lower bound of the reported margin of a stable loop; a bound below
it is the grid's value (an upper bound: stage 1), the refined one (stage 2) or 0 (unstable).

The grid's sensitivity. Where the law acts on each joint alone with the same gains on all six (a
shared layout), K(z) = k(z) I: then with P(z) = V Λ V⁻¹ diagonalised once per pose and frequency,
S = (I + κ P)⁻¹ = V (I + κ Λ)⁻¹ V⁻¹ with the scalar κ = (lag, delay) · k, and S_jj = Σ_m V_jm
(V⁻¹)_mj / (1 + κ λ_m): six divisions and a 6 × 6 product per gain set, pose and frequency, against an
inversion of I + L. It is used where cond(V) ≤ `COND_MAX` at every point, so that its difference from
the inversion (below 1e-12 relative at the condition numbers of this robot) stays far inside `TIE`;
elsewhere, and for other laws, S is the inversion itself.

For a shared layout on such a plant the grid runs in a numba kernel (`sim.margins.bound_kernels`),
which keeps of each joint only its largest |S_jj - 1/2|², where it is and the largest elsewhere:
that point is the one to refine, unless the largest elsewhere is within `TIE` of it (a near tie,
rare), when the gain set's points are found on the numpy grid. The refinement's points run in a
kernel too: the push-through form above, or, on an undamped plant (D = 0, the default robot's),
its modes: P(z) = V Π(z) V⁻¹ M⁻¹ with V the eigenvectors of M⁻¹ G and Π diagonal, each entry the
hold of one mode 1/(s² + h_m), so that S = V (I + g Π Q)⁻¹ V⁻¹ (Q = V⁻¹ M⁻¹ V) is one 6 × 6 solve
(rounding apart, the same S: tests/sim/margins/test_population.py holds each form to loop_margins').
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numba
import numpy as np
from threadpoolctl import ThreadpoolController

from ..controllers.registry import controller as declaration
from ..threads import ThreadPool
from . import bound_kernels, bound_stability
from .disk import golden_minimum
from .frequency import grid, point_sensitivity
from .linearise import frozen_plant
from .loop import ControllerForms, Loop, controller_forms, controller_response
from .shared import COND_MAX, diagonalised, joint_forms, kernel_forms, undamped_modes
from .stability import spectral_radius

__all__ = ["PopulationMargins", "Bound", "TIE", "COND_MAX", "GRID", "REFINED", "UNSTABLE", "MET"]

TIE = 1e-7
"""Relative width within which grid values count as the same minimum, and the bound's shrink factor."""

CHUNK = 32
"""Gain sets per batch of the grid (its arrays stay near 40 MB at 20 poses)."""

_BLAS = ThreadpoolController()
"""The BLAS the process has loaded, held to one thread while a bound computes (as `loop_margins` holds
it): the bound's matrices are small, and BLAS threads spinning beside them cost CPU time for nothing."""

_BESIDE = ThreadPool(max(1, numba.config.NUMBA_NUM_THREADS - 1), "discs")
"""The threads that compute the stability stage's discs while the main thread refines."""

DISC_CHUNK = 8
"""Gain sets per chunk of the discs (a few milliseconds of work), which whichever thread is free takes."""


class _Discs:
    """`PopulationMargins._discs` of a shared layout's gain sets `rows`, computed chunk by chunk by every
    thread that calls `run`: the helpers from the start, the main thread once it has refined. Each
    chunk runs serially on its thread (`threads=1`) and without the GIL, so the two cores share the
    refinement and the discs as the work comes, and each gain set's discs are the same numbers
    whichever thread computes them with whichever others."""

    def __init__(self, margins: PopulationMargins, loop: Loop, rows: np.ndarray, joint: ControllerForms):
        a, b, c, d = kernel_forms(joint, rows)
        self._modal = margins._modal
        self._rows, self._torque = bound_stability.mode_rows(a, b, c, d, loop.lag, loop.delay)
        self.out = np.empty((rows.size, margins.plant.Phi.shape[0]))
        self._next = itertools.count()  # next() is atomic under the GIL: each chunk is taken once

    def run(self) -> None:
        n = self.out.shape[0]
        for chunk in self._next:
            start = chunk * DISC_CHUNK
            if start >= n:
                return
            these = slice(start, start + DISC_CHUNK)
            self.out[these] = bound_stability.certificates(*self._modal, self._rows[these], self._torque[these], 1)


GRID, REFINED, UNSTABLE, MET = 1, 2, 3, 4
"""The stage that decided a gain set: below α_req on the grid, below it refined, unstable, at or above it."""


class Bound(NamedTuple):
    """Per gain set (N,): alpha, the disk margin bound [1] (module docstring); stage, the stage that decided
    it (`GRID`, `REFINED`, `UNSTABLE`, `MET`); spectral_radius, the largest over the poses, or for a
    shared layout an upper bound of it where the discs proved a pose stable (NaN where stage 3 did
    not run)."""

    alpha: np.ndarray
    stage: np.ndarray
    spectral_radius: np.ndarray


class PopulationMargins:
    """The frozen plant of one scenario, ready for `bound` on populations of its controller.

    scenario: a `sim.Scenario` (its robot, reference, controller, lag, delay); pose_step [s]: the
    frozen poses as `loop_margins` places them; plant: `frozen_plant(scenario, pose_step)` if made already."""

    def __init__(self, scenario, *, pose_step: float = 0.1, plant=None):
        self.scenario = scenario
        self.plant = frozen_plant(scenario, pose_step) if plant is None else plant
        self.omega = grid(self.plant.sample_time)
        empty = np.zeros((0, len(declaration(scenario.controller).gain_names), 6))
        self._empty = Loop.of(scenario, self.plant, empty)  # the lag and the delay of the scenario
        response = self._empty.plant_grid(self.omega)  # (P, F, 6, 6)
        self._response = response
        values, vectors, inverse, self.diagonal = diagonalised(response)
        self._eigenvalues = values  # (P, F, 6)
        # S_jj = Σ_m V_jm W_mj / (1 + κ λ_m): the weights as (P, F, m, j) for a product on the right
        self._weights = np.ascontiguousarray(vectors.transpose(0, 1, 3, 2) * inverse)
        # the kernels' inputs: real and imaginary parts apart, each contiguous
        self._parts = tuple(np.ascontiguousarray(part) for x in (values, self._weights) for part in (x.real, x.imag))
        self._z = np.exp(1j * self.omega * self.plant.sample_time)
        self._scalar = self._empty.scalar(self.omega)
        self._modes = undamped_modes(self.plant)
        self._modal = bound_stability.modal_plant(self.plant)

    # ------------------------------------------------------------------ forms and loops
    def forms(self, sets: np.ndarray) -> tuple[ControllerForms, ControllerForms | None]:
        """(the forms of gain sets (N, p, 6) [SI], one joint's form where the six are copies of it, else None)."""
        s = self.scenario
        form = s.fic_form if declaration(s.controller).forms else ""
        joint = joint_forms(s.controller, sets, self.plant.sample_time, form)
        if joint is not None:
            return joint
        return controller_forms(s, self.plant, sets), None

    def _loop(self, forms: ControllerForms) -> Loop:
        return Loop(self.plant, forms, lag=self._empty.lag, delay=self._empty.delay)

    # ------------------------------------------------------------------ the grid
    def _distance(self, loop: Loop, rows: np.ndarray, joint: ControllerForms | None) -> np.ndarray:
        """|S_jj - 1/2|² (n, P, F, 6) on the grid for the gain sets `rows` of `loop` (`joint`: one joint's
        form of each of its gain sets, or None)."""
        omega = self.omega
        z = np.exp(1j * omega * self.plant.sample_time)
        if joint is not None and self.diagonal:
            k = controller_response(ControllerForms(*(part[rows] for part in joint)), z[None, None, :])
            kappa = loop.scalar(omega)[None, :] * k[:, 0, :, 0, 0]  # (n, F): K(z) = k(z) I
            inverse = 1.0 / (1.0 + kappa.T[None, :, :, None] * self._eigenvalues[:, :, None, :])  # (P, F, n, m)
            S = inverse @ self._weights  # (P, F, n, j)
            S = np.moveaxis(S, 2, 0)
        else:
            K = controller_response(ControllerForms(*(part[rows] for part in loop.forms)), z[None, None, :])
            L = loop.scalar(omega)[:, None, None] * (K @ self._response[None])  # (n, P, F, 6, 6)
            S = np.einsum("...ii->...i", np.linalg.inv(np.eye(6) + L))
        return (S.real - 0.5) ** 2 + S.imag**2

    def grid_alpha(self, sets: np.ndarray) -> np.ndarray:
        """α_grid (N, 6) [1] of gain sets (N, p, 6) [SI]: each joint's least 1/|S_jj - 1/2| over the poses
        and the grid."""
        forms, joint = self.forms(sets)
        return self._grid_alpha(self._loop(forms), np.arange(sets.shape[0]), joint)[0]

    def _grid_alpha(
        self, loop: Loop, rows: np.ndarray, joint: ControllerForms | None, required: float | None = None
    ) -> tuple[np.ndarray, tuple]:
        """(α_grid (len(rows), 6), the points to refine): with `required`, the (row, pose, index, joint) of
        every gain set at or above it on the grid within `TIE` of its joint's grid minimum, found while
        the chunk's sweep is at hand rather than in a second sweep."""
        if joint is not None and self.diagonal:
            return self._kernel_grid(loop, rows, joint, required)
        return self._numpy_grid(loop, rows, joint, required)

    def _numpy_grid(
        self, loop: Loop, rows: np.ndarray, joint: ControllerForms | None, required: float | None = None
    ) -> tuple[np.ndarray, tuple]:
        """`_grid_alpha` on numpy's whole grid, chunk by chunk."""
        out = np.empty((rows.size, 6))
        ties = [np.empty(0, dtype=int)] * 4
        for start in range(0, rows.size, CHUNK):
            distance = self._distance(loop, rows[start : start + CHUNK], joint)  # (n, P, F, 6)
            farthest = distance.max(axis=(1, 2))
            with np.errstate(divide="ignore"):
                least = out[start : start + CHUNK] = 1.0 / np.sqrt(farthest)
            if required is None:
                continue
            passed = np.flatnonzero(least.min(axis=1) >= required)
            if passed.size:
                found = np.nonzero(distance[passed] * (1.0 + TIE) ** 2 >= farthest[passed, None, None, :])
                ties = [
                    np.concatenate([old, new])
                    for old, new in zip(ties, (passed[found[0]] + start, *found[1:]), strict=True)
                ]
        return out, tuple(ties)

    def _kernel_grid(
        self, loop: Loop, rows: np.ndarray, joint: ControllerForms, required: float | None
    ) -> tuple[np.ndarray, tuple]:
        """`_grid_alpha` of a shared layout on a plant that diagonalises, by `bound_kernels.grid_extremes`:
        each joint's grid maximum of |S_jj - 1/2|², where it is, and the largest elsewhere. Where that
        one is within `TIE` of the maximum (a near tie, rare), the gain set's points are found on the
        numpy grid instead; else the maximum's point is the one point to refine."""
        forms = kernel_forms(joint, rows)
        n, F = rows.size, self.omega.size
        kr, ki = np.empty((F, n)), np.empty((F, n))
        bound_kernels.loop_factors(*forms, self._z, self._scalar, kr, ki, bound_kernels.threads())
        first, second, where = np.empty((6, n)), np.empty((6, n)), np.empty((6, n), dtype=np.int64)
        bound_kernels.grid_extremes(kr, ki, *self._parts, first, second, where, bound_kernels.threads())
        with np.errstate(divide="ignore"):
            least = 1.0 / np.sqrt(first.T)  # (n, 6)
        if required is None:
            return least, (np.empty(0, dtype=int),) * 4
        passed = np.flatnonzero(least.min(axis=1) >= required)
        near = np.any(second[:, passed] * (1.0 + TIE) ** 2 >= first[:, passed], axis=0)
        alone = passed[~near]
        pose, index = np.divmod(where[:, alone].T.ravel(), F)
        ties = [np.repeat(alone, 6), pose, index, np.tile(np.arange(6), alone.size)]
        for row in passed[near]:
            distance = self._distance(loop, rows[row : row + 1], joint)[0]  # (P, F, 6)
            found = np.nonzero(distance * (1.0 + TIE) ** 2 >= distance.max(axis=(0, 1)))
            ties = [
                np.concatenate([old, new]) for old, new in zip(ties, (np.full(found[0].size, row), *found), strict=True)
            ]
        return least, tuple(ties)

    # ------------------------------------------------------------------ the refinement
    def _refined(
        self, loop: Loop, least: np.ndarray, ties: tuple, rows: np.ndarray, joint: ControllerForms | None
    ) -> np.ndarray:
        """min(grid, refined) (len(rows),) over the joints of the gain sets `rows`, each joint's grid minimum
        refined at every point within `TIE` of it (`ties`: `_grid_alpha`'s, of these rows) by
        `loop_margins`' golden section; least: α_grid (N, 6)."""
        omega = self.omega
        n, pose, index, joints = ties
        lo = np.log(omega[np.maximum(index - 1, 0)])
        hi = np.log(omega[np.minimum(index + 1, omega.size - 1)])
        at = self._point_alpha(loop, n, pose, joints, joint)
        _, refined = golden_minimum(at, lo, hi)
        out = least.min(axis=1)
        np.minimum.at(out, n, refined)
        return out[rows]

    def _point_alpha(self, loop: Loop, gains, pose, joints, joint: ControllerForms | None):
        """1/|S_jj - 1/2| (M,) of log ω (M,) [log rad/s] at the gain sets `gains`, poses `pose`, joints `joints`.

        With one joint's form, K = g I, g = scalar · k the r-state form's response, and P = C_p (zI - Φ)⁻¹ Γ:
        then S = (I + g P)⁻¹ = I - g C_p (zI - Φ + g Γ C_p)⁻¹ Γ (the push-through identity), so that
        S_jj = 1 - g C_p,j (zI - Φ + g Γ C_p)⁻¹ Γ_j is one 12-state solve with one right-hand side, in
        place of the plant's solve with six and the inversion of I + L; on an undamped plant, one
        6 × 6 solve in its modes (module docstring)."""
        rows = np.arange(gains.size)
        if joint is None:

            def at(log_omega):
                S = point_sensitivity(loop, np.exp(log_omega), gains, pose)
                return 1.0 / np.abs(S[rows, joints, joints] - 0.5)

            return at
        forms = kernel_forms(joint, np.arange(joint.A.shape[0]))
        plant = self.plant
        Phi, Gamma = np.ascontiguousarray(plant.Phi), np.ascontiguousarray(plant.Gamma)
        indices = [np.ascontiguousarray(x, dtype=np.int64) for x in (gains, pose, joints)]

        modes = self._modes

        def at(log_omega):
            out = np.empty(rows.size)
            omega = np.ascontiguousarray(np.exp(log_omega))
            T, lag, delay = plant.sample_time, loop.lag, loop.delay
            if modes is not None:
                bound_kernels.undamped_alphas(*forms, *modes, *indices, omega, T, lag, delay, out)
            else:
                bound_kernels.point_alphas(*forms, Phi, Gamma, *indices, omega, T, lag, delay, out)
            return out

        return at

    # ------------------------------------------------------------------ the three stages
    # ------------------------------------------------------------------ stability
    def _discs(self, loop: Loop, rows: np.ndarray, joint: ControllerForms) -> np.ndarray:
        """Gershgorin's bound (len(rows), P) of the spectral radius of a shared layout's gain sets `rows` at
        each pose, inf where the discs say nothing (`bound_stability.certificates`)."""
        a, b, c, d = kernel_forms(joint, rows)
        return bound_stability.certificates(*self._modal, *bound_stability.mode_rows(a, b, c, d, loop.lag, loop.delay))

    def _radius(
        self, loop: Loop, rows: np.ndarray, joint: ControllerForms | None, discs: np.ndarray | None = None
    ) -> np.ndarray:
        """The largest spectral radius over the poses (len(rows),) of the gain sets `rows`, or, for a shared
        layout, a bound of it: Gershgorin's discs in the plant's modes where they prove it below 1
        (`bound_stability`; `discs`: `_discs` of these rows if computed already), the eigenvalues
        (`loop_margins`' own computation) at the other poses."""

        def subset(which):
            return Loop(
                self.plant, ControllerForms(*(part[which] for part in loop.forms)), lag=loop.lag, delay=loop.delay
            )

        if joint is None:
            return spectral_radius(subset(rows)).max(axis=1)
        radius = self._discs(loop, rows, joint) if discs is None else discs
        which, pose = np.nonzero(~(radius < 1.0 - bound_stability.MARGIN))
        if which.size:
            radius[which, pose] = spectral_radius(subset(rows[which]), pairs=pose)[:, 0]
        return radius.max(axis=1)

    def bound(self, sets: np.ndarray, required: float) -> Bound:
        """The bound of gain sets (N, p, 6) [SI, the controller's gain order] against α_req = `required` [1]
        (module docstring)."""
        with _BLAS.limit(limits=1, user_api="blas"):
            return self._bound(np.asarray(sets, dtype=float), required)

    def _bound(self, sets: np.ndarray, required: float) -> Bound:
        N = sets.shape[0]
        forms, joint = self.forms(sets)
        loop = self._loop(forms)
        least, ties = self._grid_alpha(loop, np.arange(N), joint, required)
        alpha = least.min(axis=1)
        stage = np.full(N, GRID)
        rho = np.full(N, np.nan)
        rows = np.flatnonzero(alpha >= required)
        # the discs of every gain set the grid passed, beside the refinement (its Python and its serial
        # kernel hold one core): the refinement decides few of them (`_Discs`)
        discs = _Discs(self, loop, rows, joint) if rows.size and joint is not None else None
        helpers = [] if discs is None else [_BESIDE.submit(discs.run) for _ in range(numba.get_num_threads() - 1)]
        kept = None
        if rows.size:
            alpha[rows] = (1.0 - TIE) * self._refined(loop, least, ties, rows, joint)
            stage[rows] = REFINED
            kept = alpha[rows] >= required
            rows = rows[kept]
        radius = None
        if discs is not None:
            discs.run()
            # a helper not started yet would find nothing left to take: cancelled, it is not waited for
            # (nor, so, a pool whose threads a fork left behind)
            for helper in helpers:
                if not helper.cancel():
                    helper.result()
            radius = discs.out[kept]
        if rows.size:
            rho[rows] = self._radius(loop, rows, joint, radius)
            unstable = rows[~(rho[rows] < 1.0)]
            alpha[unstable] = 0.0
            stage[rows] = MET
            stage[unstable] = UNSTABLE
        return Bound(alpha, stage, rho)
