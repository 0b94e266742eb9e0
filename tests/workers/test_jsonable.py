"""finite_json: JSON has no NaN or infinity, so every non-finite float becomes null."""

from __future__ import annotations

import math

from workers.jsonable import finite_json


def test_finite_json():
    value = {"a": [1.0, math.nan, {"b": -math.inf}], "c": (math.inf, "x"), "d": 2}
    assert finite_json(value) == {"a": [1.0, None, {"b": None}], "c": [None, "x"], "d": 2}


def test_numpy_floats_and_other_values_pass_through():
    import numpy as np

    assert finite_json([np.float64(1.5), np.float64(np.inf), True, None, "nan"]) == [1.5, None, True, None, "nan"]
