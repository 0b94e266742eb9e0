"""Computed torque beside the paper's model-based controller: its default box, then the comparison of docs/model.md.

Both steps are default tuning jobs (`workers.run`, in process, no store): the default spiral (2 s at
1 kHz, σ = 1e-3 rad, noise seed 0), shared gains, population 100 × 20 generations of the paper's GA,
and the spec's default validation, the best re-simulated on the held-out noise seeds 1-4.

1. The box. `computed_torque` in a wide box, three decades either side of an analytic estimate of its
   outer loop (a 20 Hz natural frequency, critically damped: K_P = ω², K_D = 2ζω) and observer-PD's
   observer box widened by a decade and a half either side, with the GA seeds `BOX_SEEDS`; the box is
   then narrowed to a decade around where the seeds' best gains land (`narrowed_box`). That box is
   computed torque's default (`sim.controllers.computed_torque`), which the record checks.
2. The comparison. `computed_torque` in its default box beside `model_based` with the gravity and with
   the full feedforward in theirs, with the GA seeds `COMPARISON_SEEDS` (not the box's): each run's
   best gains re-simulated on the validation seeds, e_MS (Eq. 13), the RMS torque over the joints and
   the samples, and the saturation (the share of samples with a clipped joint), each the mean over
   the validation seeds; summarised per controller as median [min–max] over the GA seeds.

Writes into `--out`: `record.json` (settings, software versions, every job's spec and result, the
figures) and `table.md` (the box, the comparison's summary and its runs); `--from-record` rewrites
the tables from a record without running a job. Asserts nothing.

Run: `python benchmarks/computed_torque.py` from the repository root (12 jobs, a few seconds each on
two quiet cores); `--out docs/computed_torque` refreshes the committed record.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
import workers  # noqa: E402
from sim.controllers.registry import REGISTRY  # noqa: E402
from workers.spec.jobspec import stored_json  # noqa: E402
from workers.tuning.tuner import software_versions  # noqa: E402

NATURAL_FREQUENCY = 20.0  # [Hz] the analytic estimate of the outer loop
DAMPING = 1.0  # ζ of the estimate
DECADES = 3.0  # the wide box: this many decades either side of the estimate
OBSERVER_WIDENING = 1.5  # decades added either side of observer-PD's observer box
BOX_SEEDS = (1, 2, 3)
COMPARISON_SEEDS = (11, 12, 13)
VALIDATION_SEEDS = (1, 2, 3, 4)  # the default job's held-out noise seeds (its tuning seed is 0)
VARIANTS = {
    "computed_torque": ("computed torque", {"controller": "computed_torque"}),
    "model_based_gravity": ("model-based (gravity)", {"controller": "model_based"}),
    "model_based_full": ("model-based (full)", {"controller": "model_based", "scenario": {"feedforward": "full"}}),
}


def _round(value: float, step: float = 0.05, direction=round) -> float:
    """`value` to a multiple of `step` by `direction` (math.floor or math.ceil); a value on the grid stays."""
    nudge = {math.floor: 1e-9, math.ceil: -1e-9}.get(direction, 0.0)  # 0.9 / 0.05 is 17.999…
    return round(direction(value / step + nudge) * step, 10)


def wide_box() -> dict[str, tuple[float, float]]:
    """log10 bounds: K_P, K_D `DECADES` either side of ω² and 2ζω at `NATURAL_FREQUENCY`; L_P, L_D
    observer-PD's box widened by `OBSERVER_WIDENING` either side (rounded to 0.05 outwards)."""
    omega = 2.0 * math.pi * NATURAL_FREQUENCY
    estimate = {"K_P": math.log10(omega**2), "K_D": math.log10(2.0 * DAMPING * omega)}
    box = {name: (centre - DECADES, centre + DECADES) for name, centre in estimate.items()}
    for name in ("L_P", "L_D"):
        lo, hi = REGISTRY["observer_pd"].box()[name]
        box[name] = (lo - OBSERVER_WIDENING, hi + OBSERVER_WIDENING)
    return {name: (_round(lo, direction=math.floor), _round(hi, direction=math.ceil)) for name, (lo, hi) in box.items()}


def narrowed_box(best_log10: dict[str, list[float]]) -> dict[str, tuple[float, float]]:
    """A decade around where the seeds' best gains land (log10): centred on the middle of their range,
    one decade wide, or their range plus 0.1 either side where that is wider; rounded to 0.05 outwards."""
    box = {}
    for name, values in best_log10.items():
        low, high = min(values), max(values)
        half = max(0.5, (high - low) / 2.0 + 0.1)
        centre = (low + high) / 2.0
        box[name] = (_round(centre - half, direction=math.floor), _round(centre + half, direction=math.ceil))
    return box


def job(variant: str, seed: int, bounds: dict | None = None) -> workers.JobSpec:
    """The tuning job of a variant with GA seed `seed` (bounds: log10, None: the default box)."""
    spec = {**VARIANTS[variant][1], "ga": {"seed": seed}, "validation": {"noise_seeds": list(VALIDATION_SEEDS)}}
    if bounds is not None:
        spec["bounds"] = {name: list(bound) for name, bound in bounds.items()}
    return workers.validate_spec(spec)


def validation_figures(spec: workers.JobSpec, gains: dict[str, list[float]]) -> dict[str, list]:
    """The gains re-simulated on the job's validation scenarios: per seed, e_MS [deg²] (None: diverged),
    the RMS torque over the joints and samples [N·m], the peak torque [N·m] and the saturation [1]."""
    scenarios = workers.build_validation_scenarios(spec)
    arrays = {name: np.asarray(values, dtype=float) for name, values in gains.items()}
    results = sim.evaluate_scenarios(scenarios, arrays)
    return {
        "seeds": [scenario.seed for scenario in scenarios],
        "e_ms": [None if r.diverged[0] else float(r.e_ms[0]) for r in results],
        "torque_rms": [float(np.sqrt(np.mean(r.torque_rms[0] ** 2))) for r in results],
        "torque_peak": [float(np.max(r.torque_peak[0])) for r in results],
        "saturation": [float(r.saturation[0]) for r in results],
    }


def _tune(spec: workers.JobSpec) -> dict:
    start = time.perf_counter()
    _, result = workers.run(spec)
    wall = time.perf_counter() - start
    figures = validation_figures(spec, result.gains)
    return {
        "spec": stored_json(spec),
        "result": result.model_dump(mode="json"),
        "validation": figures,
        "wall_s": wall,
    }


def box_step(seeds=BOX_SEEDS) -> dict:
    """Step 1: the wide box's runs and the box narrowed from their best gains."""
    box = wide_box()
    runs = []
    for seed in seeds:
        run = _tune(job("computed_torque", seed, bounds=box))
        runs.append({"seed": seed, **run})
        gains = {name: values[0] for name, values in run["result"]["gains"].items()}
        print(f"  wide box, GA seed {seed}: J {run['result']['cost']:.4g}, gains {gains}", flush=True)
    best = {name: [math.log10(r["result"]["gains"][name][0]) for r in runs] for name in box}
    return {"wide": box, "runs": runs, "best_log10": best, "narrowed": narrowed_box(best)}


def comparison_step(seeds=COMPARISON_SEEDS) -> list[dict]:
    """Step 2: every variant in its default box with each GA seed."""
    runs = []
    for variant in VARIANTS:
        for seed in seeds:
            run = _tune(job(variant, seed))
            runs.append({"variant": variant, "seed": seed, **run})
            v = run["validation"]
            print(
                f"  {variant}, GA seed {seed}: J {run['result']['cost']:.4g}, validation e_MS "
                f"{_mean(v['e_ms']):.4g} deg², RMS τ {_mean(v['torque_rms']):.1f} N·m, "
                f"saturation {_mean(v['saturation']):.3f}",
                flush=True,
            )
    return runs


def _mean(values) -> float:
    """The mean of the values, inf if one is None (a diverged validation run)."""
    return math.inf if any(v is None for v in values) else float(np.mean(values))


def run_figures(run: dict) -> dict[str, float]:
    """One comparison run's figures: the means over the validation seeds and its tuning J."""
    v = run["validation"]
    return {
        "e_ms": _mean(v["e_ms"]),
        "torque_rms": _mean(v["torque_rms"]),
        "torque_peak": _mean(v["torque_peak"]),
        "saturation": _mean(v["saturation"]),
        "cost": run["result"]["cost"],
        "validation_cost": run["result"]["validation"]["mean"],
    }


def summarise(runs: list[dict]) -> list[dict]:
    """One row per variant, in `VARIANTS`' order: median, min and max over its GA seeds of each figure."""
    rows = []
    for variant, (label, _) in VARIANTS.items():
        figures = [run_figures(run) for run in runs if run["variant"] == variant]
        row = {"variant": variant, "label": label, "runs": len(figures)}
        for name in figures[0]:
            values = [f[name] for f in figures]
            row[name] = {"median": float(np.median(values)), "min": min(values), "max": max(values)}
        rows.append(row)
    return rows


def _spread(s: dict, fmt: str, scale: float = 1.0) -> str:
    return f"{s['median'] * scale:{fmt}} [{s['min'] * scale:{fmt}}–{s['max'] * scale:{fmt}}]"


def _bounds(box: dict) -> str:
    return ", ".join(f"{name} [{lo:g}, {hi:g}]" for name, (lo, hi) in box.items())


def summary_table(rows: list[dict]) -> str:
    """The comparison's summary: the markdown table docs/model.md quotes."""
    lines = [
        "| controller | e_MS [deg²] | RMS torque [N·m] | saturation [%] | J (tuning) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        lines.append(
            f"| {row['label']} | {_spread(row['e_ms'], '.3g')} | {_spread(row['torque_rms'], '.0f')} | "
            f"{_spread(row['saturation'], '.2f', 100.0)} | {_spread(row['cost'], '.3g')} |"
        )
    return "\n".join(lines) + "\n"


def box_table(box: dict) -> str:
    """The box step: each seed's best gains and J, the wide box and the narrowed one."""
    lines = [
        f"wide box: {_bounds(box['wide'])}",
        "",
        "| GA seed | J (tuning) | " + " | ".join(f"log10 {name}" for name in box["wide"]) + " |",
        "| --- | --- | " + " | ".join("---" for _ in box["wide"]) + " |",
    ]
    for index, run in enumerate(box["runs"]):
        values = " | ".join(f"{box['best_log10'][name][index]:.2f}" for name in box["wide"])
        lines.append(f"| {run['seed']} | {run['result']['cost']:.4g} | {values} |")
    lines += ["", f"narrowed box: {_bounds(box['narrowed'])}"]
    return "\n".join(lines) + "\n"


def runs_table(runs: list[dict]) -> str:
    """Every comparison run: its validation means and tuning J."""
    lines = [
        "| controller | GA seed | e_MS [deg²] | RMS torque [N·m] | peak torque [N·m] | saturation [%] | J (tuning) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for run in runs:
        f = run_figures(run)
        lines.append(
            f"| {VARIANTS[run['variant']][0]} | {run['seed']} | {f['e_ms']:.4g} | {f['torque_rms']:.1f} | "
            f"{f['torque_peak']:.0f} | {100.0 * f['saturation']:.2f} | {f['cost']:.4g} |"
        )
    return "\n".join(lines) + "\n"


def tables(record: dict) -> str:
    """table.md: the box, the summary and the runs."""
    return (
        "## The box\n\n"
        + box_table(record["box"])
        + "\n## The comparison (validation seeds "
        + ", ".join(map(str, VALIDATION_SEEDS))
        + "; median [min–max] over GA seeds "
        + ", ".join(map(str, COMPARISON_SEEDS))
        + ")\n\n"
        + summary_table(record["summary"])
        + "\n## Its runs\n\n"
        + runs_table(record["comparison"])
    )


def write(out: Path, record: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "record.json").write_text(json.dumps(record, indent=1, sort_keys=False) + "\n")
    (out / "table.md").write_text(tables(record))


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/computed_torque"))
    parser.add_argument("--from-record", type=Path, default=None, help="rewrite the tables from this record.json")
    return parser.parse_args(argv)


def main(argv=None) -> None:
    args = parse_args(argv)
    if args.from_record is not None:
        record = json.loads(args.from_record.read_text())
        record["summary"] = summarise(record["comparison"])
    else:
        warm = {"scenario": {"duration": 0.01}, "ga": {"seed": 1, "population": 4, "generations": 1}}
        workers.run(workers.validate_spec(warm))  # compile (or load from the numba cache) outside the timing
        load_before = os.getloadavg()
        start = time.perf_counter()
        print("1. the box: computed torque in the wide box")
        box = box_step()
        declared = REGISTRY["computed_torque"].box()
        print(f"narrowed box: {_bounds(box['narrowed'])} (declared default: {_bounds(declared)})")
        print("2. the comparison, each controller in its default box")
        comparison = comparison_step()
        record = {
            "settings": {
                "natural_frequency_hz": NATURAL_FREQUENCY,
                "damping": DAMPING,
                "decades": DECADES,
                "observer_widening": OBSERVER_WIDENING,
                "box_seeds": list(BOX_SEEDS),
                "comparison_seeds": list(COMPARISON_SEEDS),
                "validation_seeds": list(VALIDATION_SEEDS),
                "declared_box": declared,
                "wall_s": time.perf_counter() - start,
                "load_average_1min": [load_before[0], os.getloadavg()[0]],
                "versions": software_versions(),
                "python": platform.python_version(),
                "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
            },
            "box": box,
            "comparison": comparison,
            "summary": summarise(comparison),
        }
    write(args.out, record)
    print()
    print(summary_table(record["summary"]), end="")
    print(f"record in {args.out}")


if __name__ == "__main__":
    main()
