"""The kernel's schedule of blocks over threads, and that a lane's bits do not depend on it."""

import numpy as np
import pytest

import sim
from sim.engines.compiled import _kernel, run_lanes
from sim.engines.compiled.schedule import NARROW_COST, schedule
from tests.sim.engines.compiled.test_engine import CASES, REALISM, batch

FULL, NARROW = _kernel.LANES, _kernel.NARROW_LANES


def _cover(blocks, lanes):
    """Each lane's count of blocks that hold it as a real lane."""
    covered = np.zeros(lanes, dtype=int)
    for start, width in blocks:
        covered[start : min(start + width, lanes)] += 1
    return covered


def _loads(blocks, first):
    return [
        sum(1.0 if w == FULL else NARROW_COST for _, w in blocks[first[t] : first[t + 1]])
        for t in range(len(first) - 1)
    ]


@pytest.mark.parametrize("threads", [1, 2, 3, 4])
@pytest.mark.parametrize("lanes", [0, 1, 4, 5, 7, 8, 9, 12, 13, 16, 100, 103, 104, 800])
def test_every_lane_is_in_exactly_one_block(lanes, threads):
    blocks, first = schedule(lanes, threads)
    assert first.shape == (threads + 1,) and first[0] == 0 and first[-1] == len(blocks)
    assert np.all(np.diff(first) >= 0)
    assert set(blocks[:, 1].tolist()) <= {FULL, NARROW}
    np.testing.assert_array_equal(_cover(blocks, lanes), np.ones(lanes, dtype=int))
    assert np.all(blocks[:, 0] < max(lanes, 1))  # no block of padding alone


@pytest.mark.parametrize("threads", [1, 2, 4])
@pytest.mark.parametrize("lanes", [4, 6, 100, 104, 800])
def test_the_busiest_thread_has_no_more_work_than_with_full_blocks_alone(lanes, threads):
    blocks, first = schedule(lanes, threads)
    full_only = -(-lanes // FULL)
    assert max(_loads(blocks, first)) <= -(-full_only // threads)


def test_the_default_jobs_generations_share_out_evenly_on_two_threads():
    """104 lanes (a population and its new best's four validation lanes) as 12 full blocks and 2 narrow
    ones, six full and one narrow per thread; 100 lanes as 12 full and one narrow."""
    blocks, first = schedule(104, 2)
    for t in range(2):
        widths = sorted(blocks[first[t] : first[t + 1], 1].tolist())
        assert widths == [NARROW] + [FULL] * 6
    blocks, first = schedule(100, 2)
    assert sorted(blocks[:, 1].tolist()) == [NARROW] + [FULL] * 12
    assert max(_loads(blocks, first)) == pytest.approx(6 + NARROW_COST)
    # the full blocks keep their places at multiples of LANES: an individual's lanes stay neighbours
    assert all(start % FULL == 0 for start, width in blocks if width == FULL)


def test_a_bad_request_is_refused():
    with pytest.raises(ValueError, match="threads"):
        schedule(8, 0)


def _lane_results(scenario, gains, blocks_of):
    """LoopSums and series of each lane, the lanes run `blocks_of` at a time (calls of that many lanes)."""
    prepared = [scenario.prepared]
    n = next(iter(gains.values())).shape[0]
    parts = []
    for start in range(0, n, blocks_of):
        part = {name: value[start : start + blocks_of] for name, value in gains.items()}
        lanes = next(iter(part.values())).shape[0]
        parts.append(run_lanes(prepared, scenario.controller, part, np.zeros(lanes, dtype=np.int64), series=True))
    sums = [np.concatenate([getattr(p[0], field) for p in parts]) for field in parts[0][0]._fields]
    series = {name: np.concatenate([p[1][name] for p in parts], axis=1) for name in parts[0][1]}
    return sums, series


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_lane_gets_the_same_bits_in_a_narrow_block_as_in_a_full_one(case):
    """Eight lanes in one call (one full block) and four at a time (narrow blocks), with every effect on
    and gains from stable to diverging: every sum and every recorded sample equal, bit for bit."""
    controller, keywords, gains = CASES[case]
    keywords = {**keywords, **{k: v for k, v in REALISM["all"].items() if k != "robot" or "robot" not in keywords}}
    scenario = sim.Scenario(controller=controller, trajectory="sine", duration=0.15, **keywords)
    lanes = batch(gains, np.geomspace(0.3, 30.0, FULL))
    whole_sums, whole_series = _lane_results(scenario, lanes, FULL)
    narrow_sums, narrow_series = _lane_results(scenario, lanes, NARROW)
    for got, expected in zip(narrow_sums, whole_sums, strict=True):
        np.testing.assert_array_equal(got, expected)
    for name in whole_series:
        np.testing.assert_array_equal(narrow_series[name], whole_series[name], err_msg=name)
    assert np.isfinite(whole_sums[0]).all() and np.ptp(whole_sums[0]) > 0.0  # eight different, real loops
