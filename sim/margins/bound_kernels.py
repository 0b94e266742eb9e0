"""The inner loops of `sim.margins.population`'s bound for a shared layout, as numba kernels: the grid's
sensitivity through the plant diagonalised per pose and frequency, and the refinement's sensitivity at
a point through the push-through identity. Each is the numpy computation it replaces, operation for
operation but for the order of a few sums (rounding only: tests/sim/margins/test_population.py holds
them to the numpy forms).

numpy spent most of the bound's time on temporaries: the grid's (P, F, n, 6) complex arrays made
and read several times per chunk of gain sets, the refinement's batched 12 × 12 solves called
point by point through LAPACK's wrappers. Here one pass reads each plant value once per gain set
and keeps nothing but each joint's two largest distances. No `fastmath`: the kernels' results are
the same bits on every machine, as the job's history must be.

The grid's two kernels run in parallel over the gain sets, as many contiguous spans as numba has
threads (`numba.set_num_threads`), each with its own scratch: which thread computes a gain set
changes no operation of it, so the bits are those of a serial run whatever the thread count. The
bound runs between the simulation kernel's calls, never inside one, so their parallel regions do
not nest. The refinement's kernels stay serial: the golden section calls them 62 times a bound,
on a few hundred points each, too little work per parallel region (on a loaded machine each one
waited for its second thread's turn); and, called from a parallel loop, their solves ran 1.6 times
slower when loaded from numba's cache than freshly compiled, serial ones as fast either way. The
small solves are inlined into their callers (numba's `inline="always"`): the refinement's
kernels' and the loop factors' loops then see the sizes, and the factors cost a third less.

The kernels compile on first use and are cached where the compiled engine's kernel is
(`sim.engines.cache`).
"""

from __future__ import annotations

import math

import numpy as np

from ..engines.cache import use_shared_cache

use_shared_cache()  # before the kernels are defined: numba picks their cache then

from numba import get_num_threads, njit, prange  # noqa: E402 - after the cache's place is set

__all__ = ["threads", "loop_factors", "grid_extremes", "point_alphas", "undamped_alphas"]


def threads() -> int:
    """The threads a kernel's parallel loop may use now (`numba.set_num_threads`): its `threads` argument.
    Read outside the kernels, where it would keep numba from caching them."""
    return get_num_threads()


@njit(cache=True)
def parts_of(count, threads):  # pragma: no cover - compiled
    """How many spans to cut `count` independent iterations into: one per thread, none empty."""
    return max(1, min(count, threads))


@njit(cache=True)
def span(count, parts, part):  # pragma: no cover - compiled
    """(start, stop) of part `part` of `parts` contiguous spans of range(count), the first ones the longer."""
    k = np.int64(part)  # prange's index is unsigned: mixed with signed integers it would turn float
    size, extra = count // parts, count % parts
    start = k * size + min(k, extra)
    return start, start + size + (1 if k < extra else 0)


@njit(cache=True, inline="always")
def _solve(A, x, n):  # pragma: no cover - compiled
    """x <- A⁻¹ x in place for A (n, n) complex, by Gaussian elimination with partial pivoting on
    |re| + |im| (LAPACK's choice); A is overwritten."""
    for col in range(n):
        pivot, best = col, abs(A[col, col].real) + abs(A[col, col].imag)
        for row in range(col + 1, n):
            size = abs(A[row, col].real) + abs(A[row, col].imag)
            if size > best:
                pivot, best = row, size
        if pivot != col:
            for k in range(col, n):
                A[col, k], A[pivot, k] = A[pivot, k], A[col, k]
            x[col], x[pivot] = x[pivot], x[col]
        inverse = 1.0 / A[col, col]
        for row in range(col + 1, n):
            factor = A[row, col] * inverse
            if factor != 0.0:
                for k in range(col + 1, n):
                    A[row, k] -= factor * A[col, k]
                x[row] -= factor * x[col]
    for col in range(n - 1, -1, -1):
        total = x[col]
        for k in range(col + 1, n):
            total -= A[col, k] * x[k]
        x[col] = total / A[col, col]


@njit(cache=True, inline="always")
def _controller(a, b, c, d, z, work, rhs):  # pragma: no cover - compiled
    """k(z) = c (zI - a)⁻¹ b + d of one joint's r-state form: a (r, r), b (r,), c (r,), d a number."""
    r = a.shape[0]
    if r == 0:
        return d + 0j
    for u in range(r):
        for v in range(r):
            work[u, v] = -a[u, v]
        work[u, u] += z
        rhs[u] = b[u]
    _solve(work, rhs, r)
    k = 0j
    for u in range(r):
        k += c[u] * rhs[u]
    return k + d


@njit(parallel=True, cache=True)
def loop_factors(a, b, c, d, z, scalar, kr, ki, threads):  # pragma: no cover - compiled
    """κ = k(z) · scalar per gain set and frequency: forms a (n, r, r), b (n, r), c (n, r), d (n,) [SI];
    z (F,) e^{jωT_s}; scalar (F,) the lag's and the delay's factor; threads: `threads()`. Writes kr, ki (F, n),
    κ's parts."""
    n, r = a.shape[0], a.shape[1]
    parts = parts_of(n, threads)
    for part in prange(parts):
        start, stop = span(n, parts, part)
        work = np.empty((r, r), dtype=np.complex128)
        rhs = np.empty(r, dtype=np.complex128)
        for i in range(start, stop):
            for f in range(z.shape[0]):
                kappa = _controller(a[i], b[i], c[i], d[i], z[f], work, rhs) * scalar[f]
                kr[f, i] = kappa.real
                ki[f, i] = kappa.imag


@njit(parallel=True, cache=True, error_model="numpy")
def grid_extremes(kr, ki, lr, li, wr, wi, first, second, where, threads):  # pragma: no cover - compiled
    """Each joint's largest and second largest |S_jj - 1/2|² over the grid, S_jj = Σ_m w_mj / (1 + κ λ_m).

    kr, ki (F, n): κ per frequency and gain set; lr, li (P, F, 6): the plant's eigenvalues λ_m; wr, wi
    (P, F, 6, 6): the weights w_mj = V_jm (V⁻¹)_mj. Writes first, second (6, n) and where (6, n), the
    point p F + f of the largest (the first such). A NaN distance (1 + κ λ_m = 0) counts as infinite.
    threads: `threads()`."""
    n = kr.shape[1]
    parts = parts_of(n, threads)
    for part in prange(parts):
        start, stop = span(n, parts, part)
        _grid_span(kr, ki, lr, li, wr, wi, first, second, where, start, stop)


@njit(cache=True, error_model="numpy")  # no branch per division: 18 % faster, the same bits
def _grid_span(kr, ki, lr, li, wr, wi, first, second, where, start, stop):  # pragma: no cover - compiled
    """`grid_extremes` for the gain sets start … stop - 1, a span wide enough for the compiler to take
    several gain sets at once in its innermost loops. numpy's error model: 1 / 0 is inf, as the NaN
    distance above needs (Python's would raise), and no branch per division."""
    P, F, n = lr.shape[0], lr.shape[1], stop - start
    tr = np.empty((6, n))
    ti = np.empty((6, n))
    dist = np.empty(n)
    for j in range(6):
        for i in range(start, stop):
            first[j, i] = -1.0
            second[j, i] = -1.0
            where[j, i] = 0
    for p in range(P):
        for f in range(F):
            for m in range(6):
                a, b = lr[p, f, m], li[p, f, m]
                for i in range(n):
                    dr = 1.0 + (kr[f, start + i] * a - ki[f, start + i] * b)
                    di = kr[f, start + i] * b + ki[f, start + i] * a
                    scale = 1.0 / (dr * dr + di * di)
                    tr[m, i] = dr * scale
                    ti[m, i] = -di * scale
            at = p * F + f
            for j in range(6):
                for i in range(n):  # branch-free, so that the compiler may take several gain sets at once
                    sr, si = 0.0, 0.0
                    for m in range(6):
                        sr += wr[p, f, m, j] * tr[m, i] - wi[p, f, m, j] * ti[m, i]
                        si += wr[p, f, m, j] * ti[m, i] + wi[p, f, m, j] * tr[m, i]
                    x = sr - 0.5
                    dist[i] = x * x + si * si
                for i in range(n):
                    distance = dist[i]
                    if distance != distance:
                        distance = math.inf
                    if distance > first[j, start + i]:
                        second[j, start + i] = first[j, start + i]
                        first[j, start + i] = distance
                        where[j, start + i] = at
                    elif distance > second[j, start + i]:
                        second[j, start + i] = distance


@njit(cache=True, inline="always")
def _hold_and_delay(omega, T, lag, delay):  # pragma: no cover - compiled
    """(z, the lag's and the delay's factor (1 - a) z/(z - a) · z⁻ᵈ) at omega [rad/s], as
    `sim.margins.loop.Loop.scalar` computes them."""
    z = complex(math.cos(omega * T), math.sin(omega * T))
    scalar = 1.0 + 0j
    for _ in range(delay):
        scalar = scalar * z
    scalar = 1.0 / scalar
    if lag != 0.0:
        scalar = scalar * (1.0 - lag) * z / (z - lag)
    return z, scalar


@njit(cache=True, nogil=True)
def point_alphas(a, b, c, d, Phi, Gamma, gains, poses, joints, omega, T, lag, delay, out):  # pragma: no cover
    """1/|S_jj - 1/2| at points, S_jj = 1 - g C_p,j (zI - Φ + g Γ C_p)⁻¹ Γ_j (the push-through form of
    (I + g P)⁻¹, g = k(z) · the lag's and delay's factor).

    a (n, r, r), b (n, r), c (n, r), d (n,): one joint's form of each gain set [SI]; Phi (P, 12, 12),
    Gamma (P, 12, 6): the frozen plants; gains, poses, joints (M,) the points' indices; omega (M,)
    [rad/s]; T [s]; lag a = exp(-T/T_lag) (0: none); delay [samples]. Writes out (M,)."""
    r, n = a.shape[1], Phi.shape[1]
    work = np.empty((r, r), dtype=np.complex128)
    rhs = np.empty(r, dtype=np.complex128)
    closed = np.empty((n, n), dtype=np.complex128)
    x = np.empty(n, dtype=np.complex128)
    for q in range(omega.shape[0]):
        i, p, j = gains[q], poses[q], joints[q]
        z, scalar = _hold_and_delay(omega[q], T, lag, delay)
        g = _controller(a[i], b[i], c[i], d[i], z, work, rhs) * scalar
        for u in range(n):
            for v in range(n):
                closed[u, v] = -Phi[p, u, v]
            closed[u, u] += z
            for v in range(6):  # Γ C_p: C_p reads the first six states, ψ
                closed[u, v] += g * Gamma[p, u, v]
            x[u] = Gamma[p, u, j]
        _solve(closed, x, n)
        out[q] = 1.0 / abs(0.5 - g * x[j])


@njit(cache=True, nogil=True)
def undamped_alphas(  # pragma: no cover - compiled
    a, b, c, d, V, W, Q, u, beta, gains, poses, joints, omega, T, lag, delay, out
):
    """`point_alphas` for an undamped plant (D = 0), from its modes: P(z) = V Π(z) V⁻¹ M⁻¹, Π = diag π_m,
    π_m(z) = β_m (z + 1) / ((z - 1)² + u_m z) the hold of 1/(s² + h_m), h_m the eigenvalues of M⁻¹ G.
    Then S = V (I + g Π Q)⁻¹ V⁻¹ with Q = V⁻¹ M⁻¹ V: S_jj from one 6 × 6 solve.

    V, W = V⁻¹, Q: (P, 6, 6) per pose; u = 2 (1 - cos(√h_m T_s)), beta = (1 - cos(√h_m T_s)) / h_m: (P, 6)
    (their hyperbolic forms for h_m < 0); the rest as `point_alphas`. Writes out (M,)."""
    r = a.shape[1]
    work = np.empty((r, r), dtype=np.complex128)
    rhs = np.empty(r, dtype=np.complex128)
    closed = np.empty((6, 6), dtype=np.complex128)
    y = np.empty(6, dtype=np.complex128)
    modes = np.empty(6, dtype=np.complex128)
    for q in range(omega.shape[0]):
        i, p, j = gains[q], poses[q], joints[q]
        z, scalar = _hold_and_delay(omega[q], T, lag, delay)
        g = _controller(a[i], b[i], c[i], d[i], z, work, rhs) * scalar
        step = z - 1.0
        for m in range(6):
            modes[m] = g * beta[p, m] * (z + 1.0) / (step * step + u[p, m] * z)
        for m in range(6):
            for k in range(6):
                closed[m, k] = modes[m] * Q[p, m, k]
            closed[m, m] += 1.0
            y[m] = W[p, m, j]
        _solve(closed, y, 6)
        S = 0j
        for m in range(6):
            S += V[p, j, m] * y[m]
        out[q] = 1.0 / abs(S - 0.5)
