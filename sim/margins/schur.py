"""A small complex matrix's Schur form and eigenvectors, compiled: what the margin bound's stability
stage (`sim.margins.bound_stability`) needs of each mode's block, many thousand times per job, where
numpy's batched `eig` and `inv` cost more in their calls than in their arithmetic.

`schur` reduces to Hessenberg form by Householder reflections and then runs single-shift QR steps
(Wilkinson's shift, an exceptional one every tenth step); `eigenvectors` back-substitutes in the
triangular form and returns the eigenvector matrix and its inverse. Scratch arrays are passed in:
at these sizes an allocation costs as much as a QR step. No `fastmath`. Each function is inlined into
its caller (numba's `inline="always"`): the discs' kernel ran 6 % faster so, with the same bits.
"""

from __future__ import annotations

import numpy as np

from ..engines.cache import use_shared_cache

use_shared_cache()  # before the kernels are defined: numba picks its cache then

from numba import njit  # noqa: E402 - after the cache's place is set

__all__ = ["schur", "eigenvectors"]


@njit(cache=True, inline="always")
def _givens(x, y, size):  # pragma: no cover - compiled
    """(c, s) of the rotation [[c, s], [-s̄, c]] taking (x, y) to (size, 0), size = |(x, y)| > 0."""
    ax = abs(x)
    if ax == 0.0:
        return 0.0, y.conjugate() / abs(y)
    return ax / size, (x / ax) * y.conjugate() / size


@njit(cache=True, inline="always")
def _reflect_right(A, h, k, s, norm2):  # pragma: no cover - compiled
    """A (s, s) complex <- A (I - 2 h hᴴ / norm2), the reflector's nonzero part h[k + 1:]."""
    for u in range(s):
        total = 0j
        for v in range(k + 1, s):
            total += A[u, v] * h[v]
        total *= 2.0 / norm2
        for v in range(k + 1, s):
            A[u, v] -= total * h[v].conjugate()


@njit(cache=True, inline="always")
def schur(H, Q, h, cs, sn, s):  # pragma: no cover - compiled
    """H (s, s) complex <- its Schur form T = Qᴴ H Q (upper triangular), Q (s, s) <- the unitary Q: a
    Householder reduction to Hessenberg form, then single-shift QR steps (Wilkinson's shift, an
    exceptional one every tenth step). h (s,) complex, cs (s,), sn (s,) complex: scratch, passed in
    because an allocation costs as much as a QR step at these sizes. False where it does not converge."""
    eps = 2.220446049250313e-16
    for u in range(s):
        for v in range(s):
            Q[u, v] = 0.0
        Q[u, u] = 1.0
    for k in range(s - 2):
        size = 0.0
        for u in range(k + 1, s):
            size += H[u, k].real ** 2 + H[u, k].imag ** 2
        size = np.sqrt(size)
        if size == 0.0:
            continue
        head = H[k + 1, k]
        phase = head / abs(head) if head != 0.0 else 1.0 + 0j
        for u in range(s):
            h[u] = 0.0
        for u in range(k + 1, s):
            h[u] = H[u, k]
        h[k + 1] += phase * size
        norm2 = 0.0
        for u in range(k + 1, s):
            norm2 += h[u].real ** 2 + h[u].imag ** 2
        # H <- (I - 2 h hᴴ / hᴴh) H (I - 2 h hᴴ / hᴴh), Q <- Q (I - 2 h hᴴ / hᴴh)
        for v in range(s):
            total = 0j
            for u in range(k + 1, s):
                total += h[u].conjugate() * H[u, v]
            total *= 2.0 / norm2
            for u in range(k + 1, s):
                H[u, v] -= h[u] * total
        _reflect_right(H, h, k, s, norm2)
        _reflect_right(Q, h, k, s, norm2)
        for u in range(k + 2, s):
            H[u, k] = 0.0
    hi, steps = s - 1, 0
    while hi > 0:
        low = hi
        while low > 0:
            if abs(H[low, low - 1]) <= eps * (abs(H[low - 1, low - 1]) + abs(H[low, low])):
                H[low, low - 1] = 0.0
                break
            low -= 1
        if low == hi:
            hi -= 1
            steps = 0
            continue
        if low == hi - 1:  # a 2 × 2 window: one rotation onto its eigenvector ends it, no QR steps
            a, b, c, d = H[low, low], H[low, hi], H[hi, low], H[hi, hi]
            root = np.sqrt(0.25 * (a - d) * (a - d) + b * c)
            value = 0.5 * (a + d) + root
            x, y = b, value - a  # (B - λ) v = 0 from the first row, or else from the second
            if abs(x) + abs(y) < abs(value - d) + abs(c):
                x, y = value - d, c
            size = np.sqrt(x.real**2 + x.imag**2 + y.real**2 + y.imag**2)
            if size == 0.0:  # the window is λ I already
                H[hi, low] = 0.0
                hi -= 2
                steps = 0
                continue
            c_, s_ = _givens(x, y, size)
            for v in range(low, s):
                top, bottom = H[low, v], H[hi, v]
                H[low, v] = c_ * top + s_ * bottom
                H[hi, v] = -s_.conjugate() * top + c_ * bottom
            for u in range(hi + 1):
                left, right = H[u, low], H[u, hi]
                H[u, low] = c_ * left + s_.conjugate() * right
                H[u, hi] = -s_ * left + c_ * right
            for u in range(s):
                left, right = Q[u, low], Q[u, hi]
                Q[u, low] = c_ * left + s_.conjugate() * right
                Q[u, hi] = -s_ * left + c_ * right
            H[hi, low] = 0.0
            hi -= 2
            steps = 0
            continue
        steps += 1
        if steps > 60:
            return False
        if steps % 10 == 0:
            shift = H[hi, hi] + abs(H[hi, hi - 1])
        else:
            a, b, c, d = H[hi - 1, hi - 1], H[hi - 1, hi], H[hi, hi - 1], H[hi, hi]
            root = np.sqrt(0.25 * (a - d) * (a - d) + b * c)
            mean = 0.5 * (a + d)
            shift = mean + root
            if abs(mean - root - d) < abs(shift - d):
                shift = mean - root
        for u in range(low, hi + 1):
            H[u, u] -= shift
        # H - shift = G R by Givens rotations on the rows, then R G + shift: the same similarity
        for k in range(low, hi):
            x, y = H[k, k], H[k + 1, k]
            size = np.sqrt(x.real**2 + x.imag**2 + y.real**2 + y.imag**2)
            c_, s_ = (1.0, 0j) if size == 0.0 else _givens(x, y, size)
            cs[k], sn[k] = c_, s_
            for v in range(k, s):
                top, bottom = H[k, v], H[k + 1, v]
                H[k, v] = c_ * top + s_ * bottom
                H[k + 1, v] = -s_.conjugate() * top + c_ * bottom
        for k in range(low, hi):
            c_, s_ = cs[k], sn[k]
            for u in range(0, min(k + 2, hi) + 1):
                left, right = H[u, k], H[u, k + 1]
                H[u, k] = c_ * left + s_.conjugate() * right
                H[u, k + 1] = -s_ * left + c_ * right
            for u in range(s):
                left, right = Q[u, k], Q[u, k + 1]
                Q[u, k] = c_ * left + s_.conjugate() * right
                Q[u, k + 1] = -s_ * left + c_ * right
        for u in range(low, hi + 1):
            H[u, u] += shift
    return True


@njit(cache=True, inline="always")
def eigenvectors(H, Q, Y, Z, X, Xi, norms, h, cs, sn, s):  # pragma: no cover - compiled
    """X (s, s) <- eigenvectors of the matrix in H (s, s) complex, each column of unit length, and Xi <- X⁻¹,
    from its Schur form T = Qᴴ H Q: T's eigenvectors Y (unit upper triangular, by back substitution as
    LAPACK's ztrevc, whose floor on a near-zero divisor it keeps), X = Q Y, X⁻¹ = Y⁻¹ Qᴴ (Y⁻¹ unit
    upper triangular too: no pivoting, no general inverse). H and Q, Y, Z are overwritten; False
    where the QR steps do not converge. A nearly defective block gets huge entries in Xi, which the
    discs' `INVERSE_LIMIT` refuses."""
    if not schur(H, Q, h, cs, sn, s):
        return False
    eps = 2.220446049250313e-16
    for k in range(s):
        for j in range(s):
            Y[j, k] = 0.0
        Y[k, k] = 1.0
        value = H[k, k]
        floor = max(eps * abs(value), 1e-290)
        for j in range(k - 1, -1, -1):
            total = 0j
            for w in range(j + 1, k + 1):
                total += H[j, w] * Y[w, k]
            divisor = H[j, j] - value
            if abs(divisor) < floor:
                divisor = floor + 0j
            Y[j, k] = -total / divisor
    for k in range(s):
        for j in range(s):
            Z[j, k] = 0.0
        Z[k, k] = 1.0
        for j in range(k - 1, -1, -1):
            total = 0j
            for w in range(j + 1, k + 1):
                total += Y[j, w] * Z[w, k]
            Z[j, k] = -total
    for v in range(s):
        length = 0.0
        for u in range(s):
            total = 0j
            for w in range(v + 1):
                total += Q[u, w] * Y[w, v]
            X[u, v] = total
            length += total.real**2 + total.imag**2
        length = np.sqrt(length)
        norms[v] = length
        for u in range(s):
            X[u, v] = X[u, v] / length
    for u in range(s):
        for v in range(s):
            total = 0j
            for w in range(u, s):
                total += Z[u, w] * Q[v, w].conjugate()
            Xi[u, v] = norms[u] * total
    return True
