"""finite_json: JSON has no NaN or infinity, so every non-finite float becomes null; excerpt: a
value's JSON cut short. Both at any depth."""

from __future__ import annotations

import json
import math

import pytest

from workers.spec.jsonable import excerpt, finite_json


def test_finite_json():
    value = {"a": [1.0, math.nan, {"b": -math.inf}], "c": (math.inf, "x"), "d": 2}
    assert finite_json(value) == {"a": [1.0, None, {"b": None}], "c": [None, "x"], "d": 2}


def test_numpy_floats_and_other_values_pass_through():
    import numpy as np

    assert finite_json([np.float64(1.5), np.float64(np.inf), True, None, "nan"]) == [1.5, None, True, None, "nan"]


@pytest.mark.slow
def test_finite_json_goes_to_any_depth():
    deep = [math.nan, {"a": math.inf}]
    for _ in range(100_000):  # far past Python's recursion limit
        deep = [deep, 1.0]
    converted = finite_json(deep)
    for _ in range(100_000):
        assert converted[1] == 1.0
        converted = converted[0]
    assert converted == [None, {"a": None}]


def test_an_excerpt_is_the_compact_json_cut_short():
    value = {"scenario": {"trajectory_params": {"radius": [[1, 2.5], [math.nan, "x"]]}}, "b": (True, None)}
    whole = json.dumps(finite_json(value), separators=(",", ":"))
    assert excerpt(value, len(whole)) == (whole, True)
    for limit in range(1, len(whole)):
        text, complete = excerpt(value, limit)
        assert not complete and len(text) == limit and text.endswith("…")
        assert whole.startswith(text[:-1])


def test_an_excerpt_reads_no_more_than_it_shows():
    deep = 1
    for _ in range(100_000):
        deep = {"a": [deep]}
    assert excerpt(deep, 20) == ('{"a":[{"a":[{"a":[{…', False)

    class Counted(list):
        read = 0

        def __iter__(self):
            for item in super().__iter__():
                self.read += 1
                yield item

    huge = Counted(range(10**6))
    assert excerpt(huge) == (json.dumps(huge[:40], separators=(",", ":"))[:79] + "…", False)
    assert huge.read <= 40  # the excerpt's items, not the million
