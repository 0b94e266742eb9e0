"""`sim.margins.eigen`: numpy's eigenvalues, bit for bit, computed on both cores."""

import numpy as np
import pytest

import sim
from sim.margins import eigen
from sim.margins.linearise import frozen_plant
from sim.margins.loop import Loop, gain_sets


@pytest.fixture(scope="module")
def closed_loops():
    """The closed loop's state matrices (N, P, n, n) of three gain sets on the default spiral, at loop-gain
    factors from far below to past the stability boundary, with no and with two extra samples of delay."""
    scenario = sim.Scenario()
    plant = frozen_plant(scenario, 0.2)
    sets = gain_sets("model_based", np.array([[1e5, 1e3, 3e5, 1e3], [3e4, 3e2, 2e5, 8e2], [6e5, 2e3, 3e6, 2e3]]))
    loop = Loop.of(scenario, plant, sets)
    return [loop.closed(np.array([k, 1.0, 3.0]), extra) for k in (1e-5, 0.3, 1.0, 7.0) for extra in (0, 2)]


def test_the_eigenvalues_are_numpys_bit_for_bit(closed_loops):
    for matrices in closed_loops:
        got = eigen.eigenvalues(matrices)
        expected = np.linalg.eigvals(matrices)
        assert got.shape == expected.shape and got.dtype == complex
        np.testing.assert_array_equal(got, expected.astype(complex))
        np.testing.assert_array_equal(eigen.spectral_radii(matrices), np.abs(expected).max(axis=-1))


@pytest.mark.parametrize("count", [1, eigen.SPLIT_FROM - 1, eigen.SPLIT_FROM, 2 * eigen.SPLIT_FROM + 1])
def test_a_batch_split_between_threads_or_not_gives_the_same_numbers(count, rng):
    matrices = rng.standard_normal((count, 9, 9))
    np.testing.assert_array_equal(eigen.eigenvalues(matrices), np.linalg.eigvals(matrices).astype(complex))


def test_real_spectra_and_leading_axes(rng):
    symmetric = rng.standard_normal((2, 5, 6, 6))
    symmetric = symmetric + np.swapaxes(symmetric, -1, -2)
    got = eigen.eigenvalues(symmetric)
    assert got.shape == (2, 5, 6) and np.all(got.imag == 0.0)
    np.testing.assert_array_equal(got.real, np.linalg.eigvals(symmetric))


def test_a_non_finite_matrix_is_refused_as_numpy_refuses_it():
    matrix = np.eye(4)
    matrix[1, 2] = np.nan
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.eigvals(matrix)
    with pytest.raises(np.linalg.LinAlgError):
        eigen.eigenvalues(matrix)


def test_the_kernel_is_in_use():
    """numba's binding of LAPACK is found here (else the numpy path would pass the tests above unseen)."""
    assert eigen._RGEEV is not None
