"""The engine's rounding fingerprint (`sim.engines.rounding`): the same on one machine, in another
process too, and moved by a change of one bit in what it hashes."""

import subprocess
import sys

import numpy as np

import sim
from sim.engines import rounding


def test_the_fingerprint_is_the_same_in_another_process():
    here = rounding.fingerprint()
    assert len(here) == 12 and int(here, 16) >= 0
    there = subprocess.run(
        [sys.executable, "-c", "from sim.engines.rounding import fingerprint; print(fingerprint())"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert there == here


def test_one_bit_of_one_cost_moves_it(monkeypatch):
    here = rounding.fingerprint()
    evaluate = sim.evaluate

    def one_ulp_off(scenario, gains, **kwargs):
        result = evaluate(scenario, gains, **kwargs)
        if scenario.controller == "computed_torque":
            result.cost[3] = np.nextafter(result.cost[3], np.inf)
        return result

    monkeypatch.setattr(sim, "evaluate", one_ulp_off)
    rounding.fingerprint.cache_clear()
    try:
        assert rounding.fingerprint() != here
    finally:
        rounding.fingerprint.cache_clear()
