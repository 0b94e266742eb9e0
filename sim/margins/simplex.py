"""Nelder-Mead on many problems at once: scipy's `minimize(method="Nelder-Mead")`, step for step.

`mu_polished` polishes the μ bound of each gain set's worst point from where its descent ended;
with a front of many gain sets, scipy's simplex in a Python loop cost more in its bookkeeping than
in the singular values it asks for. `nelder_mead` runs the same algorithm on Q problems together:
every problem takes the steps scipy takes (its initial simplex, reflection, expansion, the two
contractions, the shrink, its sort and its stopping test, with scipy's default coefficients and
non-adaptive form), in the same floating-point operations, so each one ends where scipy ends it;
only the objective is called once per step for all the problems that need it, on a batch.
"""

from __future__ import annotations

import numpy as np

__all__ = ["nelder_mead"]

_NONZDELT, _ZDELT = 0.05, 0.00025  # scipy's initial simplex: each coordinate 5 % out, or 0.00025 from 0
_RHO, _CHI, _PSI, _SIGMA = 1.0, 2.0, 0.5, 0.5  # reflection, expansion, contraction, shrink


def _sorted(sim: np.ndarray, fsim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(fsim, axis=1)
    return np.take_along_axis(sim, order[:, :, None], axis=1), np.take_along_axis(fsim, order, axis=1)


def nelder_mead(f, x0: np.ndarray, *, xatol: float, fatol: float, maxiter: int) -> tuple[np.ndarray, np.ndarray]:
    """The minima of Q problems by scipy's Nelder-Mead: (x (Q, n), f(x) (Q,)), f(x) the least of the last
    simplex's values, as scipy's `fun`.

    f: the objectives, vectorised: (rows (M,) problem indices, X (M, n)) -> (M,) each row's value at its
    point; x0: (Q, n) the starting points; xatol, fatol, maxiter as scipy's options (maxiter set, so
    the number of evaluations is not limited)."""
    x0 = np.asarray(x0, dtype=float)
    Q, n = x0.shape
    sim = np.repeat(x0[:, None, :], n + 1, axis=1)
    for k in range(n):
        column = sim[:, k + 1, k]
        sim[:, k + 1, k] = np.where(column != 0, (1 + _NONZDELT) * column, _ZDELT)
    every = np.arange(Q)
    fsim = f(np.repeat(every, n + 1), sim.reshape(Q * (n + 1), n)).reshape(Q, n + 1)
    sim, fsim = _sorted(sim, fsim)
    sim, fsim = _sorted(sim, fsim)  # scipy sorts twice before its first step
    active = every
    iterations = 1
    while active.size and iterations < maxiter:
        s, fs = sim[active], fsim[active]
        spread = np.abs(s[:, 1:] - s[:, :1]).reshape(active.size, -1).max(axis=1)
        done = (spread <= xatol) & (np.abs(fs[:, :1] - fs[:, 1:]).max(axis=1) <= fatol)
        active, s, fs = active[~done], s[~done], fs[~done]
        if not active.size:
            break
        xbar = s[:, 0]
        for j in range(1, n):  # np.add.reduce over the vertices but the worst, in their order
            xbar = xbar + s[:, j]
        xbar = xbar / n
        worst = s[:, -1]
        xr = (1 + _RHO) * xbar - _RHO * worst
        fxr = f(active, xr)
        expand = fxr < fs[:, 0]
        accept = ~expand & (fxr < fs[:, -2])
        outside = ~expand & ~accept & (fxr < fs[:, -1])
        inside = ~expand & ~accept & ~outside
        second = np.where(
            expand[:, None],
            (1 + _RHO * _CHI) * xbar - _RHO * _CHI * worst,
            np.where(
                outside[:, None], (1 + _PSI * _RHO) * xbar - _PSI * _RHO * worst, (1 - _PSI) * xbar + _PSI * worst
            ),
        )
        asked = expand | outside | inside
        f_second = np.full(active.size, np.nan)
        f_second[asked] = f(active[asked], second[asked])
        new_x, new_f = xr.copy(), fxr.copy()
        take = (expand & (f_second < fxr)) | (outside & (f_second <= fxr)) | (inside & (f_second < fs[:, -1]))
        new_x[take], new_f[take] = second[take], f_second[take]
        shrink = (outside | inside) & ~take
        keep = ~shrink
        s[keep, -1], fs[keep, -1] = new_x[keep], new_f[keep]
        if np.any(shrink):
            shrunk = s[shrink]
            shrunk[:, 1:] = shrunk[:, :1] + _SIGMA * (shrunk[:, 1:] - shrunk[:, :1])
            count = int(shrink.sum())
            values = f(np.repeat(active[shrink], n), shrunk[:, 1:].reshape(count * n, n)).reshape(count, n)
            s[shrink] = shrunk
            fs[shrink, 1:] = values
        sim[active], fsim[active] = _sorted(s, fs)
        iterations += 1
    return sim[:, 0], fsim.min(axis=1)
