"""What narrow blocks buy the default job's kernel calls (`sim.engines.compiled.schedule`). Asserts nothing.

1. A block's time by its width: 8 lanes (one full block) and 4 lanes (one narrow block) of the default
   box's first-generation draws on the 2 s spiral, one thread; their ratio is the schedule's
   `NARROW_COST`.
2. Calls of 96, 100 and 104 lanes on the machine's threads with the schedule and with full blocks
   alone (every block of 8, handed out in order as numba's loop over blocks did before), alternately,
   median of `--repeat` each; and the lanes' results of the two, which must be the same bits.

Run: `python benchmarks/kernel_schedule.py` from the repository root (about half a minute).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
from sim.engines import compiled  # noqa: E402
from sim.engines.compiled import _kernel  # noqa: E402
from sim.engines.compiled.schedule import NARROW_COST  # noqa: E402


def _draws(n: int, seed: int = 3) -> dict:
    """Log-uniform draws from the default model_based box, per individual the same on all joints."""
    box = sim.controllers.registry.controller("model_based").boxes[""]
    low, high = np.array([b[0] for b in box.values()]), np.array([b[1] for b in box.values()])
    values = 10.0 ** (low + (high - low) * np.random.default_rng(seed).random((n, low.size)))
    return {name: np.repeat(values[:, i : i + 1], 6, axis=1) for i, name in enumerate(box)}


def _full_blocks_only(lanes: int, threads: int):
    """Blocks of 8 alone, split among the threads in contiguous runs as numba's static loop split them."""
    count = -(-lanes // _kernel.LANES)
    blocks = np.array([[b * _kernel.LANES, _kernel.LANES] for b in range(count)], dtype=np.int64).reshape(-1, 2)
    shares = [len(part) for part in np.array_split(np.arange(count), threads)]
    return blocks, np.concatenate([[0], np.cumsum(shares)]).astype(np.int64)


def _call(prepared, gains, lanes: int):
    return compiled.run_lanes([prepared], "model_based", gains, np.zeros(lanes, dtype=np.int64))[0]


def _timed(prepared, gains, lanes: int, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        _call(prepared, gains, lanes)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args(argv)
    prepared = sim.Scenario().prepared
    gains = _draws(104)
    compiled.warm_up()
    threads = numba.get_num_threads()

    numba.set_num_threads(1)
    widths = {}
    for lanes in (_kernel.LANES, _kernel.NARROW_LANES):
        part = {name: value[:lanes] for name, value in gains.items()}
        widths[lanes] = _timed(prepared, part, lanes, args.repeat)
    numba.set_num_threads(threads)
    print(f"one block, one thread (median of {args.repeat}):")
    print(f"  {_kernel.LANES} lanes (full):   {widths[_kernel.LANES] * 1e3:.2f} ms")
    print(f"  {_kernel.NARROW_LANES} lanes (narrow): {widths[_kernel.NARROW_LANES] * 1e3:.2f} ms")
    ratio = widths[_kernel.NARROW_LANES] / widths[_kernel.LANES]
    print(f"  narrow / full: {ratio:.2f} (schedule.NARROW_COST = {NARROW_COST})")

    print(f"calls on {threads} threads, alternately (median of {args.repeat} each):")
    real = compiled.schedule
    for lanes in (96, 100, 104):
        part = {name: value[:lanes] for name, value in gains.items()}
        times = {"schedule": [], "full blocks": []}
        results = {}
        for _ in range(args.repeat):
            for label, planner in (("schedule", real), ("full blocks", _full_blocks_only)):
                compiled.schedule = planner
                try:
                    start = time.perf_counter()
                    results[label] = _call(prepared, part, lanes)
                    times[label].append(time.perf_counter() - start)
                finally:
                    compiled.schedule = real
        same = all(np.array_equal(a, b) for a, b in zip(results["schedule"], results["full blocks"], strict=True))
        medians = {label: statistics.median(values) for label, values in times.items()}
        print(
            f"  {lanes} lanes: schedule {medians['schedule'] * 1e3:.2f} ms, full blocks alone "
            f"{medians['full blocks'] * 1e3:.2f} ms ({medians['schedule'] / medians['full blocks']:.3f}); "
            f"results {'the same bits' if same else 'DIFFER'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
