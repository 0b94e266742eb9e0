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
"""

from __future__ import annotations

import numpy as np

from ..engines.cache import use_shared_cache

use_shared_cache()  # before the kernel is defined: numba picks its cache then

from numba import njit  # noqa: E402 - after the cache's place is set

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


def certificates(Phi, Gamma, rows, torque) -> np.ndarray:
    """The discs' bound (n, P) of the spectral radius of each gain set's loop at each pose (inf where the
    discs say nothing): `modal_plant`'s Φ̃, Γ̃ and `mode_rows`' rows, torque. The blocks' eigenvectors
    come from one batched eigenproblem (numpy's: LAPACK per 4 × 4 block costs less there than one
    call at a time), the discs from a kernel."""
    n, s = rows.shape[:2]
    P = Phi.shape[0]
    blocks = np.broadcast_to(rows[:, None, None], (n, P, 6, s, s)).copy()
    own_plant = np.einsum("pmamb->pmab", Phi)  # (P, 6, 2, 2): each mode's own plant
    own_input = np.einsum("pmam->pma", Gamma)  # (P, 6, 2)
    blocks[:, :, :, 0:2, :] = own_input[None, :, :, :, None] * torque[:, None, None, None, :]
    blocks[:, :, :, 0:2, 0:2] += own_plant[None]
    _, vectors = np.linalg.eig(blocks)
    vectors = np.ascontiguousarray(vectors, dtype=np.complex128)
    with np.errstate(all="ignore"):
        try:
            inverse = np.linalg.inv(vectors)
        except np.linalg.LinAlgError:  # a defective block somewhere: each block on its own
            inverse = np.stack([_inverse_or_nan(v) for v in vectors.reshape(-1, s, s)]).reshape(vectors.shape)
    out = np.empty((n, P))
    _discs(Phi, Gamma, np.ascontiguousarray(blocks), torque, vectors, np.ascontiguousarray(inverse), out)
    return out


def _inverse_or_nan(matrix: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        return np.full(matrix.shape, np.nan, dtype=np.complex128)


@njit(cache=True)
def _discs(Phi, Gamma, blocks, torque, vectors, inverses, out):  # pragma: no cover - compiled
    n, P, s = blocks.shape[0], blocks.shape[1], blocks.shape[3]
    X = np.empty((6, s, s), dtype=np.complex128)
    Xi = np.empty((6, s, s), dtype=np.complex128)
    t = np.empty((6, s), dtype=np.complex128)
    centre = np.empty((6, s), dtype=np.complex128)
    row_sum = np.empty((6, s))
    column_sum = np.empty((6, s))
    coupled = np.empty((2, s), dtype=np.complex128)
    product = np.empty((s, s), dtype=np.complex128)
    own = np.empty((s, s), dtype=np.complex128)
    across = np.empty((6, s, 6))  # Σ_v |F_mk[u, v]|: row (m, u)'s coupling from mode k
    down = np.empty((6, s, 6))  # Σ_u |F_mk[u, v]|: column (k, v)'s coupling from mode m
    modes = np.empty((6, 6))
    scale = np.empty(6)
    for i in range(n):
        for p in range(P):
            trusted = True
            for m in range(6):  # each mode's block in its eigenvectors: F_mm = X⁻¹ B X - Λ, rounding only
                largest = 0.0
                for u in range(s):
                    for v in range(s):
                        X[m, u, v] = vectors[i, p, m, u, v]
                        Xi[m, u, v] = inverses[i, p, m, u, v]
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
                            total += blocks[i, p, m, u, w] * X[m, w, v]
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
            across[:] = 0.0
            down[:] = 0.0
            for m in range(6):
                for k in range(6):
                    if k == m:
                        continue
                    # E_mk X_k: the plant's rows of mode m from mode k's states
                    for a in range(2):
                        for v in range(s):
                            coupled[a, v] = (
                                Phi[p, m, a, k, 0] * X[k, 0, v]
                                + Phi[p, m, a, k, 1] * X[k, 1, v]
                                + Gamma[p, m, a, k] * t[k, v]
                            )
                    for u in range(s):
                        for v in range(s):
                            size = abs(Xi[m, u, 0] * coupled[0, v] + Xi[m, u, 1] * coupled[1, v])
                            across[m, u, k] += size
                            down[k, v, m] += size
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
