"""What a margin constraint costs the default job, and what it buys: the default job beside the same
job with `constraints.disk_gain_margin_min_db` = 6, side by side. Asserts nothing.

Both jobs (`{"ga": {"seed": S}}`: model_based on the 2 s spiral, population 100, 20 generations,
four validation seeds, and the same with the constraint) run in this process (`workers.run`, no
store) `--repeat` times each, alternately, so that a change of the machine's load touches both.
Printed: every wall time and CPU time (this process's, `time.process_time`), the medians and their
ratio against the target (at most 1.3), the load average before and after, the time inside the
margin bound (`workers.tuning.margin_bound.MarginBound.alpha`, wall and CPU, and the CPU time of
the gain sets' linear forms and of its grid, refinement and stability stages), the CPU time of its
setup (`MarginBound.__init__`, once a job) and how many individuals each of its stages decided.
Then what the two results say (J, e_MS, the worst joint's RMS torque, feasibility, the reported
disk margin): with `--record FILE` written as JSON, which docs/api.md's table of the two
jobs is made from (`python benchmarks/margin_constraint.py --record docs/margin_constraint.json
--repeat 3`; tests/workers/test_margin_constraint_record.py ties the page and the record).

Run from the repository root: `python benchmarks/margin_constraint.py` (a few minutes).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workers  # noqa: E402
from sim.engines import warm  # noqa: E402
from sim.engines.rounding import fingerprint  # noqa: E402
from sim.margins import population  # noqa: E402
from workers.tuning import margin_bound  # noqa: E402

TARGET = 1.3
LIMIT_DB = 6.0
STAGES = {
    population.GRID: "grid",
    population.REFINED: "refined",
    population.UNSTABLE: "unstable",
    population.MET: "met",
}


def specs(seed: int) -> dict[str, dict]:
    """The two jobs' specs as submitted: the default job and the same with the 6 dB constraint."""
    return {
        "unconstrained": {"ga": {"seed": seed}},
        "constrained": {"ga": {"seed": seed}, "constraints": {"disk_gain_margin_min_db": LIMIT_DB}},
    }


PARTS = {
    "forms": (population.PopulationMargins, "forms"),
    "grid": (population.PopulationMargins, "_grid_alpha"),
    "refinement": (population.PopulationMargins, "_refined"),
    "discs": (population._Discs, "run"),
    "stability": (population.PopulationMargins, "_radius"),
}
"""The bound's stages, timed (CPU) inside it: where its time goes (the gain sets' linear forms, then
the three stages, the stability stage's discs apart). The discs run on their threads beside the
refinement and after it, serially on each: their CPU is each thread's own (`time.thread_time`); the
other parts' the process's (`time.process_time`, numba's threads included), the refinement's thus
with the discs computed beside it, and every part's with numba's threads spinning idle a few
milliseconds after a parallel loop."""

THREAD_TIMED = {"discs"}


def _timed(owner, name, inside, key):
    real = getattr(owner, name)
    clock = time.thread_time if key.removesuffix(" cpu") in THREAD_TIMED else time.process_time
    lock = threading.Lock()

    def timed(*args, **kwargs):
        cpu = clock()
        try:
            return real(*args, **kwargs)
        finally:
            with lock:
                inside[key] += clock() - cpu

    setattr(owner, name, timed)
    return lambda: setattr(owner, name, real)


def _one(spec: dict) -> tuple[dict, workers.TuningResult]:
    inside = {"bound wall": 0.0, "bound cpu": 0.0, **{f"{part} cpu": 0.0 for part in PARTS}, "setup cpu": 0.0}
    stages: Counter = Counter()
    real_alpha, real_bound = margin_bound.MarginBound.alpha, population.PopulationMargins.bound
    restore = [_timed(owner, name, inside, f"{part} cpu") for part, (owner, name) in PARTS.items()]
    # the bound's setup, once a job: the frozen plants of its loops, their grid responses and modes
    restore.append(_timed(margin_bound.MarginBound, "__init__", inside, "setup cpu"))

    def alpha(self, gains):
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            return real_alpha(self, gains)
        finally:
            inside["bound wall"] += time.perf_counter() - wall
            inside["bound cpu"] += time.process_time() - cpu

    def bound(self, sets, required):
        found = real_bound(self, sets, required)
        stages.update(STAGES[int(s)] for s in found.stage)
        return found

    margin_bound.MarginBound.alpha, population.PopulationMargins.bound = alpha, bound
    try:
        wall, cpu = time.perf_counter(), time.process_time()
        _, result = workers.run(workers.validate_spec(spec))
        times = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu, **inside}
    finally:
        margin_bound.MarginBound.alpha, population.PopulationMargins.bound = real_alpha, real_bound
        for put_back in reversed(restore):
            put_back()
    return {**times, **{f"stage {name}": stages[name] for name in STAGES.values()}}, result


def outcome(result: workers.TuningResult) -> dict:
    """What docs/api.md's table shows of a result."""
    margins = result.margins
    return {
        "J": result.cost,
        "e_ms_deg2": result.e_ms,
        "torque_rms_max_joint": max(result.torque_rms),
        "feasible": result.feasible,
        "constraint_violation": result.constraint_violation,
        "stable": margins.stable,
        "disk_gain_margin_db": margins.disk_gain_margin_db,
        "disk_phase_margin_deg": margins.disk_phase_margin_deg,
        "spectral_radius_max": margins.spectral_radius_max,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--record", type=Path, help="write the two results' figures and the times as JSON")
    args = parser.parse_args()
    jobs = specs(args.seed)
    # the engine's kernel loaded, and the bound's kernels compiled or loaded: all of them, whichever stage
    # a small job reaches (`sim.engines.warm.load_margin_kernels`), so that no timed job compiles
    small = {"ga": {"seed": 1, "population": 4, "generations": 1}}
    workers.run(workers.validate_spec({**small, "constraints": {"disk_gain_margin_min_db": LIMIT_DB}}))
    warm.load_margin_kernels()
    load = (os.getloadavg(),)
    runs: dict[str, list[dict]] = {name: [] for name in jobs}
    results = {}
    for _ in range(args.repeat):
        for name, spec in jobs.items():
            times, results[name] = _one(spec)
            runs[name].append(times)
            print(f"{name:>13}: wall {times['wall']:6.1f} s, cpu {times['cpu']:6.1f} s", flush=True)
    medians = {name: {key: statistics.median(r[key] for r in rows) for key in rows[0]} for name, rows in runs.items()}
    ratio = medians["constrained"]["wall"] / medians["unconstrained"]["wall"]
    cpu_ratio = medians["constrained"]["cpu"] / medians["unconstrained"]["cpu"]
    print(
        f"the default job (ga.seed {args.seed}) and with disk_gain_margin_min_db = {LIMIT_DB:g},"
        f" {args.repeat} runs each:"
    )
    for name, m in medians.items():
        print(
            f"  {name:>13}: median wall {m['wall']:.2f} s, cpu {m['cpu']:.2f} s; in the bound {m['bound wall']:.2f} s"
            f" wall, {m['bound cpu']:.2f} s cpu (" + ", ".join(f"{part} {m[f'{part} cpu']:.2f}" for part in PARTS) + ")"
            f"; its setup {m['setup cpu']:.2f} s cpu"
        )
    print(f"  ratio of the medians: wall {ratio:.3f}, cpu {cpu_ratio:.3f} (target at most {TARGET:g})")
    after = os.getloadavg()
    print(f"  load average (1, 5, 15 min) before and after: {load[0]}, {after}")
    print(
        "  stages of the constrained job's bound (individuals):",
        {k: v for k, v in runs["constrained"][0].items() if k.startswith("stage")},
    )
    for name, result in results.items():
        print(f"  {name:>13}: {outcome(result)}")
    if args.record is not None:
        record = {
            "made_by": "python benchmarks/margin_constraint.py --record",
            "rounding": fingerprint(),  # whole GA runs reproduce only where the engine rounds alike
            "specs": jobs,
            "results": {name: outcome(result) for name, result in results.items()},
            "times": {
                "runs": runs,
                "medians": medians,
                "wall_ratio": ratio,
                "cpu_ratio": cpu_ratio,
                "load_average": {"before": load[0], "after": after},
            },
        }
        args.record.write_text(json.dumps(record, indent=1, default=float) + "\n")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
