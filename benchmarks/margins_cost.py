"""What the result's margins and drift add to the default job (`benchmarks/tuning.py --margins`).

The default job (`workers.run` of `{"ga": {"seed": S}}`, no store) runs in this process `repeat`
times with its result's margins and drift (`workers.tuning.margins.with_margins`, as the tuner
calls it, and `start_margins`, which starts them beside the last generation's rest) and `repeat`
times with them left out (the tuner's result as it was before them),
alternately, so that a change of the machine's load touches both. Printed: every wall time and CPU
time (this process's, `time.process_time`: what the job itself used, whatever else the machine
runs), the medians, the differences of the medians, and the time of the margins and drift alone in
the runs that compute them. Asserts nothing.
"""

from __future__ import annotations

import statistics
import time

import workers
from workers.tuning import tuner as tuner_module

__all__ = ["compare"]


def _left_out(spec, scenario, result):
    return result


def _not_started(spec, scenario, gains):
    return None


def _one(spec, *, margins: bool) -> dict[str, float]:
    real = tuner_module.with_margins
    inside = {"wall": 0.0, "cpu": 0.0}

    def timed(*args):
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            return real(*args)
        finally:
            inside["wall"] += time.perf_counter() - wall
            inside["cpu"] += time.process_time() - cpu

    tuner_module.with_margins = timed if margins else _left_out
    real_start = tuner_module.start_margins  # the last generation's best starts its margins early
    tuner_module.start_margins = real_start if margins else _not_started
    try:
        wall, cpu = time.perf_counter(), time.process_time()
        _, result = workers.run(spec)
        out = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
    finally:
        tuner_module.with_margins = real
        tuner_module.start_margins = real_start
    assert (result.margins is not None) is margins
    return {**out, "margins wall": inside["wall"], "margins cpu": inside["cpu"]}


def compare(repeat: int, seed: int) -> None:
    spec = workers.validate_spec({"ga": {"seed": seed}})
    _one(workers.validate_spec({"ga": {"seed": seed, "population": 4, "generations": 1}}), margins=True)  # warm
    runs: dict[str, list[dict[str, float]]] = {"without": [], "with": []}
    for _ in range(repeat):
        runs["without"].append(_one(spec, margins=False))
        runs["with"].append(_one(spec, margins=True))
    medians = {
        side: {key: statistics.median(run[key] for run in values) for key in values[0]} for side, values in runs.items()
    }
    print(f"the default job (ga.seed {seed}) in this process, {repeat} runs each, alternately:")
    for side, values in runs.items():
        walls = ", ".join(f"{run['wall']:.3f}" for run in values)
        cpus = ", ".join(f"{run['cpu']:.3f}" for run in values)
        print(
            f"  {side:<7} margins: wall {walls} s (median {medians[side]['wall']:.3f}); cpu {cpus} s "
            f"(median {medians[side]['cpu']:.3f})"
        )
    added = {key: medians["with"][key] - medians["without"][key] for key in ("wall", "cpu")}
    print(f"  added by the margins and drift: wall {added['wall']:+.3f} s, cpu {added['cpu']:+.3f} s (medians)")
    alone = ", ".join(f"{run['margins wall']:.3f}" for run in runs["with"])
    print(
        f"  the margins and drift alone: wall {alone} s (median {medians['with']['margins wall']:.3f}), "
        f"cpu median {medians['with']['margins cpu']:.3f} s"
    )
