"""Wall time of `sim.margins.loop_margins` on the default spiral (2 s, pose_step 0.1 s: 20 frozen poses):
prints a table (wall and this process's CPU time, and the load average before and after), asserts
nothing.

Per controller: one gain set (the sim tests' stable gains, `tests/helpers/plant.py`'s STABLE, the
first call's set-up of scipy and the kernel cache excluded by a warm-up call) and a front of 100
(log-uniform draws from the controller's default box, seed 0; draws whose loop is unstable get no
margins and cost only their spectral radius). The issue's budget on two cores: 0.2 s for one gain
set, 5 s for 100.

Run: `python benchmarks/margins.py` from the repository root (a few minutes).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
from sim.margins import loop_margins  # noqa: E402
from tests.helpers.plant import STABLE  # noqa: E402


def _draws(controller: str, n: int) -> np.ndarray:
    box = sim.controllers.REGISTRY[controller].box()
    rng = np.random.default_rng(0)
    low, high = np.array([b[0] for b in box.values()]), np.array([b[1] for b in box.values()])
    return 10.0 ** rng.uniform(low, high, (n, low.size))


def _timed(controller: str, gains: np.ndarray) -> tuple[float, float, list]:
    """(wall [s], this process's CPU time [s], the margins) of one `loop_margins` call."""
    start, cpu = time.perf_counter(), time.process_time()
    out = loop_margins(None, sim.Scenario(controller=controller), controller, gains)
    return time.perf_counter() - start, time.process_time() - cpu, out


def main() -> None:
    controllers = sys.argv[1:] or list(sim.names.CONTROLLERS)
    loop_margins(None, sim.Scenario(), "model_based", np.array(list(STABLE["model_based"].values())))
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) at the start")
    print("| controller | one gain set, wall [s] | cpu [s] | front of 100, wall [s] | cpu [s] | stable of 100 |")
    print("| --- | --- | --- | --- | --- | --- |")
    for controller in controllers:
        one, one_cpu, _ = _timed(controller, np.array(list(STABLE[controller].values())))
        hundred, hundred_cpu, out = _timed(controller, _draws(controller, 100))
        stable = sum(item["stable"] for item in out)
        row = f"| {controller} | {one:.3f} | {one_cpu:.3f} | {hundred:.2f} | {hundred_cpu:.2f} | {stable} |"
        print(row, flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) at the end")


if __name__ == "__main__":
    main()
