"""The bound's stability stage for a shared layout: the closed loop at a pose proved stable by Gershgorin's
discs in the inertia's modes, without its eigenvalues; the spectral radius only where the discs do not
prove it.

With the same law on each joint alone, the controller's, the delay's and the lag's states are six
copies of one joint's, so any orthonormal change of the joints' coordinates W leaves them as they are
and changes only the plant: Φ̃ = (I₂ ⊗ W)ᵀ Φ (I₂ ⊗ W), Γ̃ = (I₂ ⊗ W)ᵀ Γ W. In the eigenvectors W of the
inertia M_q, the plant is six modes q_m, q'_m that only gravity (and an uneven friction) couples, weak
beside the controller's stiffness. Grouping each mode's states (its plant's two, its copies of the
joint's s - 2), the closed loop is A = diag(B_m) + E, each B_m (s × s) one mode's loop, E the coupling,
which reaches only the plant's rows. With X_m the eigenvectors of B_m (Λ_m its eigenvalues) and
X = diag(X_m), X⁻¹ A X = Λ + F (F_mm = X_m⁻¹ B_m X_m - Λ_m, rounding only; F_mn = X_m⁻¹ E_mn X_n), and
by Gershgorin every eigenvalue of A lies in a disc about some Λ_i + F_ii of radius the row's (or every
one in one of the column's) other |F_ik|, and so for D (Λ + F) D⁻¹, D = d_m on mode m's states
(Osborne's balancing of the modes' couplings: a weak coupling one way, the plant's velocity rows
from another mode's angles, needs it). The largest |Λ_i + F_ii| + radius is thus at least the
spectral radius; below 1 - `MARGIN` (by rows or columns, balanced or not) the loop is stable at that
pose, with room to spare for the rounding of `loop_margins`' own eigenvalues. Six s × s eigenproblems and a few
hundred products per gain set and pose cost less than the (12 + 6 (s - 2))-state one.

The discs hold for any invertible X whose inverse is computed to rounding: X need not be LAPACK's
eigenvectors, only near enough to them for F to be small. So one compiled kernel does it all
(`_certificates`): each block's eigenvectors from its Schur form (`sim.margins.schur`, inlined
into it: numba's cache keys a kernel by its own file's text, so an edit there must touch this
file too), then the discs. Each block's eigenvectors are unique to a phase, which leaves every |F_ik| as it is: the
bound is numpy's eigenvectors' to rounding (2.7e-11 relative at most on the default job's
populations), and the stage's answer (stable or not) is the eigenvalues' wherever the discs prove
nothing. No `fastmath`: the same bits on every machine.
"""

from __future__ import annotations

import numpy as np

from ..engines.cache import use_shared_cache

use_shared_cache()  # before the kernel is defined: numba picks its cache then

from numba import get_num_threads, njit, prange  # noqa: E402 - after the cache's place is set

from .bound_kernels import parts_of, span  # noqa: E402 - after the cache's place is set
from .schur import eigenvectors as _eigenvectors  # noqa: E402 - after the cache's place is set

__all__ = ["MARGIN", "modal_plant", "mode_rows", "certificates"]

MARGIN = 1e-6
"""The discs must stay this far inside the unit circle: far beyond the rounding of either computation."""

INVERSE_LIMIT = 1e6
"""Largest entry of a block's inverse eigenvector matrix (its columns of unit length) that a disc is
trusted with: beyond it the block is nearly defective and its discs say nothing."""


def modal_plant(plant) -> tuple[np.ndarray, np.ndarray]:
    """(Φ̃ (P, 6, 2, 6, 2) [m, a, n, b], Γ̃ (P, 6, 2, 6) [m, a, n]) of frozen plants `plant` in the
    orthonormal eigenvectors W of their inertia M (P, 6, 6): a, b = 0 for q [rad], 1 for q' [rad/s]."""
    _, W = np.linalg.eigh(plant.M)
    P = W.shape[0]
    T = np.zeros((P, 12, 12))
    T[:, :6, :6] = W
    T[:, 6:, 6:] = W
    Phi = np.swapaxes(T, 1, 2) @ plant.Phi @ T
    Gamma = np.swapaxes(T, 1, 2) @ plant.Gamma @ W
    return (
        np.ascontiguousarray(Phi.reshape(P, 2, 6, 2, 6).transpose(0, 2, 1, 4, 3)),
        np.ascontiguousarray(Gamma.reshape(P, 2, 6, 6).transpose(0, 2, 1, 3)),
    )


def mode_rows(a, b, c, d, lag: float, delay: int) -> tuple[np.ndarray, np.ndarray]:
    """One mode's loop but for its plant rows, as `Loop.closed` makes each joint's: rows (n, s, s), rows
    2 … s - 1 filled (the delay line, the controller, the lag), and torque (n, s), the command over the
    mode's states [q, q', delay line, controller, lag], s = 2 + delay + r + (1 with a lag).

    a (n, r, r), b (n, r), c (n, r), d (n,): one joint's form of each gain set [SI]; lag a = exp(-T/T_lag)
    (0: none); delay [samples]."""
    n, r = a.shape[0], a.shape[1]
    w0, c0 = 2, 2 + delay
    s = c0 + r + (1 if lag else 0)
    select = w0 + delay - 1 if delay else 0  # e = -(ψ, or the delay line's last)
    command = np.zeros((n, s))
    command[:, c0 : c0 + r] = c
    command[:, select] -= d
    torque = command
    if lag:
        torque = (1.0 - lag) * command
        torque[:, s - 1] += lag
    rows = np.zeros((n, s, s))
    if delay:
        rows[:, w0, 0] = 1.0
        for i in range(1, delay):
            rows[:, w0 + i, w0 + i - 1] = 1.0
    rows[:, c0 : c0 + r, c0 : c0 + r] = a
    rows[:, c0 : c0 + r, select] -= b
    if lag:
        rows[:, s - 1] = torque
    return np.ascontiguousarray(rows), np.ascontiguousarray(torque)


def certificates(Phi, Gamma, rows, torque, threads: int | None = None) -> np.ndarray:
    """The discs' bound (n, P) of the spectral radius of each gain set's loop at each pose (inf where the
    discs say nothing): `modal_plant`'s Φ̃, Γ̃ and `mode_rows`' rows, torque. One compiled pass: each
    block's eigenvectors from its Schur form (`_eigenvectors`), then the discs; numpy's batched
    eigenproblems cost a LAPACK call with its workspace query and balancing per s × s block, several
    times the arithmetic itself. threads: how many of numba's threads the pass uses (all by default)."""
    n = rows.shape[0]
    out = np.empty((n, Phi.shape[0]))
    _certificates(
        np.ascontiguousarray(Phi, dtype=float),
        np.ascontiguousarray(Gamma, dtype=float),
        np.ascontiguousarray(rows, dtype=float),
        np.ascontiguousarray(torque, dtype=float),
        out,
        get_num_threads() if threads is None else threads,  # read here: inside, numba would not cache it
    )
    return out


@njit(parallel=True, cache=True, nogil=True)  # nogil: threads compute the discs beside the refinement
def _certificates(Phi, Gamma, rows, torque, out, threads):  # pragma: no cover - compiled
    """`certificates` in parallel over the (gain set, pose) pairs, in contiguous spans each with its own
    scratch: a pair's discs are the same bits whichever thread computes them."""
    pairs = rows.shape[0] * Phi.shape[0]
    parts = parts_of(pairs, threads)
    for part in prange(parts):
        start, stop = span(pairs, parts, part)
        _certificate_span(Phi, Gamma, rows, torque, out, start, stop)


@njit(cache=True)
def _certificate_span(Phi, Gamma, rows, torque, out, start, stop):  # pragma: no cover - compiled
    """The discs' bound of the pairs start … stop - 1, pair q being gain set q // P at pose q % P."""
    P, s = Phi.shape[0], rows.shape[1]
    block = np.empty((6, s, s))
    H = np.empty((s, s), dtype=np.complex128)
    Qs = np.empty((s, s), dtype=np.complex128)
    Y = np.empty((s, s), dtype=np.complex128)
    Z = np.empty((s, s), dtype=np.complex128)
    norms = np.empty(s)
    h = np.empty(s, dtype=np.complex128)
    cs = np.empty(s)
    sn = np.empty(s, dtype=np.complex128)
    X = np.empty((6, s, s), dtype=np.complex128)
    Xi = np.empty((6, s, s), dtype=np.complex128)
    t = np.empty((6, s), dtype=np.complex128)
    centre = np.empty((6, s), dtype=np.complex128)
    row_sum = np.empty((6, s))
    column_sum = np.empty((6, s))
    plant_re = np.empty((6, 3, s))  # X_m's plant rows (q, q') and t_m, mode m's torque
    plant_im = np.empty((6, 3, s))
    left_re = np.empty((6, 2, s))  # X_m⁻¹'s plant columns
    left_im = np.empty((6, 2, s))
    coupled_re = np.empty((2, s))
    coupled_im = np.empty((2, s))
    column = np.empty(s)
    product = np.empty((s, s), dtype=np.complex128)
    own = np.empty((s, s), dtype=np.complex128)
    across = np.empty((6, s, 6))  # Σ_v |F_mk[u, v]|: row (m, u)'s coupling from mode k
    down = np.empty((6, s, 6))  # Σ_u |F_mk[u, v]|: column (k, v)'s coupling from mode m
    modes = np.empty((6, 6))
    scale = np.empty(6)
    for pair in range(start, stop):
        i, p = divmod(pair, P)
        trusted = True
        for m in range(6):  # each mode's block in its eigenvectors: F_mm = X⁻¹ B X - Λ, rounding only
            for u in range(s):
                for v in range(s):
                    block[m, u, v] = rows[i, u, v]
            for a in range(2):  # the mode's own plant rows: its input times the torque, its own plant
                for v in range(s):
                    block[m, a, v] = Gamma[p, m, a, m] * torque[i, v]
                for b in range(2):
                    block[m, a, b] += Phi[p, m, a, m, b]
            for u in range(s):
                for v in range(s):
                    H[u, v] = block[m, u, v]
            if not _eigenvectors(H, Qs, Y, Z, X[m], Xi[m], norms, h, cs, sn, s):
                trusted = False
                break
            largest = 0.0
            for u in range(s):
                for v in range(s):
                    size = abs(Xi[m, u, v])
                    if not size <= largest:
                        largest = size
            if not largest <= INVERSE_LIMIT:
                trusted = False
                break
            for u in range(s):
                for v in range(s):
                    total = 0j
                    for w in range(s):
                        total += block[m, u, w] * X[m, w, v]
                    product[u, v] = total
            for u in range(s):
                for v in range(s):
                    total = 0j
                    for w in range(s):
                        total += Xi[m, u, w] * product[w, v]
                    own[u, v] = total
            for u in range(s):
                centre[m, u] = own[u, u]
                row_sum[m, u] = 0.0
                column_sum[m, u] = 0.0
            for u in range(s):
                for v in range(s):
                    if u != v:
                        size = abs(own[u, v])
                        row_sum[m, u] += size
                        column_sum[m, v] += size
            for v in range(s):
                total = 0j
                for u in range(s):
                    total += torque[i, u] * X[m, u, v]
                t[m, v] = total
        if not trusted:
            out[i, p] = np.inf
            continue
        # in real parts, each |.| a square root of a sum of squares (no hypot): the loop below is
        # most of the kernel's work, 30 mode pairs × s² entries per gain set and pose
        for m in range(6):
            for v in range(s):
                for a in range(2):
                    plant_re[m, a, v] = X[m, a, v].real
                    plant_im[m, a, v] = X[m, a, v].imag
                plant_re[m, 2, v] = t[m, v].real
                plant_im[m, 2, v] = t[m, v].imag
            for u in range(s):
                for a in range(2):
                    left_re[m, a, u] = Xi[m, u, a].real
                    left_im[m, a, u] = Xi[m, u, a].imag
        across[:] = 0.0
        down[:] = 0.0
        for m in range(6):
            for k in range(6):
                if k == m:
                    continue
                # E_mk X_k: the plant's rows of mode m from mode k's states
                for a in range(2):
                    f0, f1, g = Phi[p, m, a, k, 0], Phi[p, m, a, k, 1], Gamma[p, m, a, k]
                    for v in range(s):
                        coupled_re[a, v] = f0 * plant_re[k, 0, v] + f1 * plant_re[k, 1, v] + g * plant_re[k, 2, v]
                        coupled_im[a, v] = f0 * plant_im[k, 0, v] + f1 * plant_im[k, 1, v] + g * plant_im[k, 2, v]
                for v in range(s):
                    column[v] = 0.0
                for u in range(s):
                    ar, ai = left_re[m, 0, u], left_im[m, 0, u]
                    br, bi = left_re[m, 1, u], left_im[m, 1, u]
                    total = 0.0
                    for v in range(s):
                        re = (
                            ar * coupled_re[0, v]
                            - ai * coupled_im[0, v]
                            + br * coupled_re[1, v]
                            - bi * coupled_im[1, v]
                        )
                        im = (
                            ar * coupled_im[0, v]
                            + ai * coupled_re[0, v]
                            + br * coupled_im[1, v]
                            + bi * coupled_re[1, v]
                        )
                        size = np.sqrt(re * re + im * im)
                        total += size
                        column[v] += size
                    across[m, u, k] = total
                for v in range(s):
                    down[k, v, m] += column[v]
        # the discs of D (Λ + F) D⁻¹ too, D = d_m on mode m's states: Osborne's balancing of the
        # modes' couplings, which the discs of a weak one-way coupling need
        for m in range(6):
            scale[m] = 1.0
            for k in range(6):
                modes[m, k] = 0.0
                for u in range(s):
                    modes[m, k] = max(modes[m, k], across[m, u, k])
        for _ in range(8):
            for m in range(6):
                out_m, in_m = 0.0, 0.0
                for k in range(6):
                    out_m += modes[m, k] / scale[k]
                    in_m += modes[k, m] * scale[k]
                if out_m > 0.0 and in_m > 0.0:
                    scale[m] = np.sqrt(in_m / out_m)
        best, finite = np.inf, True
        for balanced in range(2):
            by_rows, by_columns = 0.0, 0.0
            for m in range(6):
                for u in range(s):
                    rows_m, columns_m = row_sum[m, u], column_sum[m, u]
                    for k in range(6):
                        ratio = scale[m] / scale[k] if balanced else 1.0
                        rows_m += ratio * across[m, u, k]
                        columns_m += down[m, u, k] / ratio
                    radius = abs(centre[m, u])
                    if not (rows_m < np.inf and columns_m < np.inf and radius < np.inf):
                        finite = False  # NaN or inf: no disc at all
                    by_rows = max(by_rows, radius + rows_m)
                    by_columns = max(by_columns, radius + columns_m)
            best = min(best, by_rows, by_columns)
        out[i, p] = best if finite else np.inf
