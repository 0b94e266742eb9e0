"""The knee of a front: the point nearest the utopia point in normalised J and E."""

from __future__ import annotations

import pytest

from app.cli.front import knee_index


def _front(*pairs):
    return [{"cost": j, "effort": e} for j, e in pairs]


def test_the_knee_is_nearest_the_utopia_point_whatever_the_units():
    front = _front((1.0, 100.0), (2.0, 10.0), (10.0, 0.0))
    assert knee_index(front) == 1  # normalised (0, 1), (0.11, 0.1), (1, 0)
    scaled = [{"cost": p["cost"] * 1e-3, "effort": p["effort"] * 1e6} for p in front]
    assert knee_index(scaled) == 1


def test_a_tie_goes_to_the_lower_cost_and_a_single_point_is_its_own_knee():
    assert knee_index(_front((1.0, 1.0), (2.0, 0.0))) == 0
    assert knee_index(_front((3.0, 0.5))) == 0
    with pytest.raises(ValueError, match="empty front"):
        knee_index([])
