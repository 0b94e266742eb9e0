"""Disk and classical margins from a loop's sensitivity, and the multi-loop bound.

Loop-at-a-time: with the loop broken at input j alone and the others closed, the loop transfer
l_j satisfies S_jj = 1/(1 + l_j), S = (I + L)⁻¹ the input sensitivity. Its balanced disk margin
(skew 0) is α_j = min_ω 1/|S_jj - 1/2|, the disk's gain margin 20 log10((1 + α/2)/(1 - α/2)) dB and
its phase margin 2 atan(α/2) (the formulas of python-control's `disk_margins`). The classical
margins of l_j are python-control's `stability_margins`: the gain margin 1/|l_j| at the phase
crossover nearest to 0 dB, the phase margin 180° + ∠l_j at the gain crossover of least |PM|.

Multi-loop: the loops perturbed together by six independent complex factors have the disk margin
1/μ(S - I/2) for six complex scalar blocks. μ's upper bound inf_D σ̄(D (S - I/2) D⁻¹), D > 0
diagonal (the bound LAPACK-style codes such as SLICOT's AB13MD compute, which python-control's
`disk_margins` calls), gives a lower bound of the true multi-loop margin; `mu_upper` computes it.
"""

from __future__ import annotations

import numpy as np

from .simplex import nelder_mead

__all__ = [
    "disk_gain_db",
    "disk_phase_deg",
    "mu_upper",
    "mu_descended",
    "mu_polished",
    "frobenius_bound",
    "golden_minimum",
    "GOLDEN",
]

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def disk_gain_db(alpha):
    """The balanced disk's gain margin [dB] of disk margin(s) α: inf for α ≥ 2."""
    alpha = np.asarray(alpha, dtype=float)
    half = alpha / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 20.0 * np.log10((1.0 + half) / (1.0 - half))
    return np.where(half >= 1.0, np.inf, out)


def disk_phase_deg(alpha):
    """The balanced disk's phase margin [deg] of disk margin(s) α: 2 atan(α/2), 90° from α = 2 on."""
    alpha = np.asarray(alpha, dtype=float)
    return np.where(alpha >= 2.0, 90.0, np.degrees(2.0 * np.arctan(alpha / 2.0)))


def frobenius_bound(M: np.ndarray, sweeps: int = 6) -> np.ndarray:
    """An upper bound of inf_D σ̄(D M D⁻¹) for M (..., 6, 6): ‖D M D⁻¹‖_F after a few Osborne sweeps
    (each d_i times sqrt(column norm / row norm) off the diagonal), which is at least σ̄ of the same
    scaling and so at least the infimum. -> (...)."""
    power = np.abs(M) ** 2
    diagonal = np.einsum("...ii->...i", power).copy()
    off = power - diagonal[..., None] * np.eye(M.shape[-1])
    d = np.ones(M.shape[:-1])
    for _ in range(sweeps):
        scaled = off * (d[..., :, None] / d[..., None, :]) ** 2
        rows, columns = scaled.sum(axis=-1), scaled.sum(axis=-2)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where((rows > 0) & (columns > 0), np.sqrt(np.sqrt(columns / rows)), 1.0)
        d = d * ratio
    scaled = off * (d[..., :, None] / d[..., None, :]) ** 2
    return np.sqrt(scaled.sum(axis=(-1, -2)) + diagonal.sum(axis=-1))


def mu_upper(M: np.ndarray, iterations: int = 400) -> np.ndarray:
    """inf over positive diagonal D of σ̄(D M D⁻¹), M (Q, 6, 6) -> (Q,).

    σ̄ is convex in log D; its gradient along log d_i is σ̄ (|u_i|² - |v_i|²), u, v the top singular
    vectors, so the minimum is where they agree in modulus. Descended with a step per matrix that
    grows while σ̄ falls and halves (the step undone) where it does not."""
    return _descend(M, iterations)[0]


def _descend(M: np.ndarray, iterations: int, floor=None) -> tuple[np.ndarray, np.ndarray]:
    """(σ̄ (Q,), log D (Q, 6)) where each matrix's descent ended: at 400 steps, where its step fell below
    1e-12, or (with `floor` (Q,)) where σ̄ fell below its floor."""
    Q, n = M.shape[0], M.shape[-1]
    x = np.zeros((Q, n))
    step = np.full(Q, 0.5)

    def top(x, rows):
        d = np.exp(x)
        scaled = M[rows] * (d[:, :, None] / d[:, None, :])
        u, s, vh = np.linalg.svd(scaled)
        return s[:, 0], np.abs(u[:, :, 0]) ** 2 - np.abs(vh[:, 0, :]) ** 2

    value, gradient = top(x, np.arange(Q))
    active = np.arange(Q)  # a matrix whose step fell below 1e-12 has stopped: no SVD of it again
    for _ in range(iterations):
        trial = x[active] - step[active, None] * gradient[active]
        trial -= trial[:, :1]
        new_value, new_gradient = top(trial, active)
        better = new_value < value[active]
        x[active[better]] = trial[better]
        value[active[better]] = new_value[better]
        gradient[active[better]] = new_gradient[better]
        step[active] = np.where(better, step[active] * 1.5, step[active] * 0.5)
        going = step[active] >= 1e-12
        if floor is not None:
            going &= ~(value[active] < floor[active])
        active = active[going]
        if not active.size:
            break
    return value, x


def mu_descended(M: np.ndarray, iterations: int = 400, floor=None) -> tuple[np.ndarray, np.ndarray]:
    """(`mu_upper` (Q,), log D (Q, 6) where its descent ended) of M (Q, 6, 6): the end is where
    `mu_polished` starts, each matrix's path its own whatever the batch. With `floor` (Q,), a matrix
    stops once its σ̄ is below its floor (its value then above `mu_upper`'s, its end elsewhere): for a
    caller that wants only the largest, and knows it is at least the floor."""
    return _descend(M, iterations, floor)


def mu_polished(M: np.ndarray, ends: np.ndarray | None = None) -> np.ndarray:
    """`mu_upper` of a few matrices M (Q, 6, 6) polished by Nelder-Mead from the descent's end (`ends`
    (Q, 6) log D, `mu_descended`'s of the same matrices; None: descended here): where σ̄'s top two values
    meet at the minimum (a kink), the descent crawls, the simplex does not. scipy's simplex, run on
    all Q together (`sim.margins.simplex`). -> (Q,)."""
    if ends is None:
        ends = _descent_end(M)  # one batched descent for all; each matrix's path is its own
    start = ends[:, 1:] - ends[:, :1]

    def value(rows, x):
        d = np.exp(np.concatenate([np.zeros((x.shape[0], 1)), x], axis=1))
        return np.linalg.svd(M[rows] * (d[:, :, None] / d[:, None, :]), compute_uv=False)[:, 0]

    if M.shape[0] < BATCHED_FROM:  # scipy's own loop has less to do per step than the batch
        from scipy.optimize import minimize  # noqa: PLC0415 - scipy.optimize loads in 0.3 s; only here is it needed

        fun = np.array(
            [
                minimize(
                    lambda x, q=q: value(np.array([q]), x[None])[0], start[q], method="Nelder-Mead", options=_SIMPLEX
                ).fun
                for q in range(M.shape[0])
            ]
        )
    else:
        _, fun = nelder_mead(value, start, **_SIMPLEX)
    return np.minimum(fun, value(np.arange(M.shape[0]), start))


_SIMPLEX = {"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000}
"""The polish's Nelder-Mead options."""

BATCHED_FROM = 4
"""Matrices from which the polish runs its simplexes as one batch (`sim.margins.simplex`)."""


def _descent_end(M: np.ndarray, iterations: int = 400) -> np.ndarray:
    """log D (Q, 6) where `mu_upper`'s descent ends."""
    return _descend(M, iterations)[1]


def golden_minimum(f, lo: np.ndarray, hi: np.ndarray, iterations: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """The minimum of f (vectorised: (M,) -> (M,)) on each [lo, hi] by golden section: (x, f(x)), (M,) each."""
    a, b = lo.copy(), hi.copy()
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        left = fc < fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        new_c, new_d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        c2 = np.where(left, new_c, d)
        d2 = np.where(left, c, new_d)
        evaluate = np.where(left, c2, d2)
        fe = f(evaluate)
        fc, fd = np.where(left, fe, fd), np.where(left, fc, fe)
        c, d = c2, d2
    x = np.where(fc < fd, c, d)
    return x, np.minimum(fc, fd)
