import numpy as np
import pytest

import sim


@pytest.fixture(scope="session")
def robot():
    return sim.Robot.default()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_poses(rng, n):
    """(n, 6) poses within a few cm and degrees of home: reachable, away from singularities."""
    scale = np.array([0.05, 0.05, 0.04, 0.08, 0.08, 0.1])
    return sim.HOME + rng.uniform(-1.0, 1.0, (n, 6)) * scale
