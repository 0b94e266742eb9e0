"""The batched Nelder-Mead (`sim.margins.simplex`) against scipy's, problem by problem, and the μ polish
built on it against the polish it replaced (scipy's simplex on one matrix at a time)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from sim.margins.disk import BATCHED_FROM, mu_descended, mu_polished
from sim.margins.simplex import nelder_mead

OPTIONS = {"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000}


def _scipy(f, x0, **options):
    best = minimize(f, x0, method="Nelder-Mead", options=options)
    return best.x, best.fun


def test_each_problem_ends_where_scipys_simplex_ends_it():
    rng = np.random.default_rng(4)
    centres = rng.normal(size=(7, 3))
    scales = rng.uniform(0.5, 20.0, (7, 3))
    x0 = rng.normal(size=(7, 3)) * 3.0
    x0[2, 1] = 0.0  # scipy's initial simplex steps a zero coordinate by 0.00025, not by 5 %

    def one(q):
        # a valley with a kink (the absolute value) and a curved floor: every kind of step is taken
        return lambda x: float(np.sum(scales[q] * (x - centres[q]) ** 2) + abs(x[0] - x[1]) + np.cos(x[2]))

    def batched(rows, X):
        return np.sum(scales[rows] * (X - centres[rows]) ** 2, axis=1) + np.abs(X[:, 0] - X[:, 1]) + np.cos(X[:, 2])

    x, fun = nelder_mead(batched, x0, **OPTIONS)
    for q in range(7):
        expected_x, expected_fun = _scipy(one(q), x0[q], **OPTIONS)
        np.testing.assert_array_equal(x[q], expected_x)
        assert fun[q] == expected_fun


def test_the_iteration_limit_stops_each_problem_as_scipy_does():
    rng = np.random.default_rng(5)
    x0 = rng.normal(size=(3, 4))

    def batched(rows, X):
        return np.sum((X - rows[:, None]) ** 2 * np.arange(1, 5), axis=1)

    x, fun = nelder_mead(batched, x0, xatol=1e-14, fatol=1e-16, maxiter=25)
    for q in range(3):
        expected_x, expected_fun = _scipy(
            lambda v, q=q: float(batched(np.array([q]), v[None])[0]), x0[q], xatol=1e-14, fatol=1e-16, maxiter=25
        )
        np.testing.assert_array_equal(x[q], expected_x)
        assert fun[q] == expected_fun


def test_the_mu_polish_is_scipys_on_each_matrix():
    rng = np.random.default_rng(6)
    M = rng.normal(size=(5, 6, 6)) + 1j * rng.normal(size=(5, 6, 6))
    M[0] = np.diag(rng.uniform(1, 2, 6)) + 1e-3 * M[0]  # nearly diagonal: the top two singular values meet
    _, ends = mu_descended(M)
    polished = mu_polished(M, ends)
    for q in range(5):

        def value(x, one=M[q]):
            d = np.exp(np.concatenate([[0.0], x]))
            return np.linalg.svd(one * (d[:, None] / d[None, :]), compute_uv=False)[0]

        _, fun = _scipy(value, ends[q, 1:] - ends[q, :1], **OPTIONS)
        assert polished[q] == min(fun, value(ends[q, 1:] - ends[q, :1]))
    np.testing.assert_array_equal(mu_polished(M), polished)  # descended here: the same ends
    # a few matrices are polished by scipy's own loop, to the same numbers
    assert BATCHED_FROM > 2
    np.testing.assert_array_equal(mu_polished(M[:2], ends[:2]), polished[:2])
