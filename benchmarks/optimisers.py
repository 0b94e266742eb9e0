"""Which optimiser? The paper's GA beside DE, CMA-ES and PSO at equal budget, on every controller.

Each optimiser × controller × GA seed is one default tuning job (`workers.run`, in-process, no store)
with only `controller`, `algorithm.name` and `ga.seed` set: the default spiral (2 s at 1 kHz, σ = 1e-3
rad, noise seed 0), the default box and shared gains, population 100 × 20 generations (for CMA-ES
λ = population), 2,000 evaluations, each optimiser with the options of `workers.algorithms` (pymoo's
defaults), and the spec's default validation: the best of each generation re-simulated on four
held-out noise seeds (1-4) on the nominal plant. Reported per optimiser × controller, as median
[min–max] over the seeds (quartiles too in the CSV and the record): the best J (the tuning cost,
Eq. 12, on noise seed 0) and its excess [%] over the lowest J any run of that controller found; the
validation cost (the mean J of the final best over the held-out seeds) and its excess over the
lowest validation cost of the controller; the evaluations each seed needed to come within
WITHIN of the lowest J; the diverged share of the simulated individuals; the wall time per job.
The figure: per controller, the median best J so far against the evaluations per optimiser with
the seeds' min–max band, and below it the same as excess [%] over the lowest J found.

Writes into `--out`: `runs.csv` (one row per job), `summary.csv` and `table.md` (one row per
optimiser × controller), `record.json` (settings, software versions, every job's spec, history and
result, the summary) and `convergence.png`. `--from-record` re-aggregates a record without running
a job. Asserts nothing.

Run: `python benchmarks/optimisers.py` from the repository root (80 jobs of 2-3 s each on two quiet
cores: a few minutes); `--out docs/optimisers` refreshes the committed record.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import ticker  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
import workers  # noqa: E402
from workers.spec.jobspec import stored_json  # noqa: E402
from workers.tuning.tuner import software_versions  # noqa: E402

CONTROLLERS = ("pid", "fic", "observer_pd", "model_based")
OPTIMISERS = ("ga", "de", "cmaes", "pso")
LABELS = {"ga": "GA (paper)", "de": "DE", "cmaes": "CMA-ES", "pso": "PSO", "nsga2": "NSGA-II"}
SEEDS = (1, 2, 3, 4, 5)
WITHIN = 1e-3  # "converged": a best J within 0.1 % of the lowest any run found
FLOOR_PCT = 1e-4  # [%] the excess panels' floor (a run at the reference has excess 0)


@dataclass
class Run:
    """One job: its best J (tuning cost) and validation mean of the final best, and its curve."""

    controller: str
    optimiser: str
    seed: int
    best_cost: float
    validation_cost: float | None
    gap: float | None
    e_ms: float | None
    evaluations: int
    diverged_share: float
    at_bound: str
    wall_s: float
    monotone: bool  # the best J the history reports never rises
    curve_evaluations: list[int]
    curve_best: list[float]


def spread(values) -> dict[str, float]:
    """median, quartiles (linear interpolation), min, max and count of `values` (NaNs dropped)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        nan = float("nan")
        return {"median": nan, "q1": nan, "q3": nan, "min": nan, "max": nan, "n": 0}
    q1, median, q3 = np.percentile(v, [25, 50, 75])
    return {
        "median": float(median),
        "q1": float(q1),
        "q3": float(q3),
        "min": float(v.min()),
        "max": float(v.max()),
        "n": int(v.size),
    }


def best_at(evaluations, best, grid) -> np.ndarray:
    """The best J so far of one run at each evaluation count of `grid`: the best of its last row with
    at most that many evaluations (NaN before its first row). evaluations, best: (G,) per history row."""
    evaluations, best, grid = np.asarray(evaluations), np.asarray(best, dtype=float), np.asarray(grid)
    index = np.searchsorted(evaluations, grid, side="right") - 1
    return np.where(index >= 0, best[np.maximum(index, 0)], np.nan)


def median_curve(runs: list[Run]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(grid, median, min, max) of the runs' best J so far, on the union of their evaluation counts
    from the first count every run has reached."""
    grid = np.unique(np.concatenate([r.curve_evaluations for r in runs]))
    grid = grid[grid >= max(r.curve_evaluations[0] for r in runs)]
    values = np.stack([best_at(r.curve_evaluations, r.curve_best, grid) for r in runs])
    return grid, np.median(values, axis=0), values.min(axis=0), values.max(axis=0)


def evaluations_to(run: Run, target: float) -> int | None:
    """The evaluations after which `run`'s best J was first at or below `target` (None: never)."""
    return next((e for e, b in zip(run.curve_evaluations, run.curve_best, strict=True) if b <= target), None)


def summarise(runs: list[Run], within: float = WITHIN) -> list[dict]:
    """One row per (controller, optimiser), in the order they first appear: the spreads over the seeds
    of the best J, of its excess [%] over the lowest J any run of the controller found (the
    reference), of the validation cost and its excess over the lowest validation cost, and of the
    gap; the evaluations each run needed to come within `within` (a share) of the reference (None
    where it did not) and the medians of the evaluations, diverged share and wall time."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.controller, r.optimiser), []).append(r)
    reference, validation_reference = {}, {}
    for r in runs:
        reference[r.controller] = min(reference.get(r.controller, np.inf), r.best_cost)
        if r.validation_cost is not None:
            low = validation_reference.get(r.controller, np.inf)
            validation_reference[r.controller] = min(low, r.validation_cost)
    rows = []
    for (controller, optimiser), group in groups.items():
        ref, vref = reference[controller], validation_reference.get(controller)
        rows.append(
            {
                "controller": controller,
                "optimiser": optimiser,
                "seeds": [r.seed for r in group],
                "reference_cost": ref,
                "best_cost": spread(r.best_cost for r in group),
                "excess_pct": spread(100.0 * (r.best_cost / ref - 1.0) for r in group),
                "validation_cost": spread(r.validation_cost for r in group),
                "validation_excess_pct": spread(
                    None if r.validation_cost is None else 100.0 * (r.validation_cost / vref - 1.0) for r in group
                ),
                "gap": spread(r.gap for r in group),
                "evaluations_to_within": [evaluations_to(r, ref * (1.0 + within)) for r in group],
                "evaluations": spread(r.evaluations for r in group)["median"],
                "diverged_share": spread(r.diverged_share for r in group)["median"],
                "wall_s": spread(r.wall_s for r in group)["median"],
                "at_bound": sum(bool(r.at_bound) for r in group),
                "non_monotone": sum(not r.monotone for r in group),
            }
        )
    return rows


def run_one(controller: str, optimiser: str, seed: int, args) -> tuple[Run, dict]:
    spec = workers.validate_spec(
        {
            "controller": controller,
            "algorithm": {"name": optimiser},
            "ga": {"seed": seed, "population": args.population, "generations": args.generations},
            "scenario": {"engine": args.engine, "duration": args.duration},
        }
    )
    start = time.perf_counter()
    history, result = workers.run(spec)
    wall = time.perf_counter() - start
    best = [row.best_cost for row in history]
    validation = result.validation
    run = Run(
        controller=controller,
        optimiser=optimiser,
        seed=seed,
        best_cost=result.cost,
        validation_cost=None if validation is None else validation.mean,
        gap=None if validation is None else validation.gap,
        e_ms=result.e_ms,
        evaluations=history[-1].evaluations,
        diverged_share=sum(row.n_diverged for row in history) / history[-1].evaluations,
        at_bound=" ".join(result.at_bound),
        wall_s=wall,
        monotone=bool(np.all(np.diff(best) <= 0.0)),
        curve_evaluations=[row.evaluations for row in history],
        curve_best=best,
    )
    job = {
        "spec": stored_json(spec),
        "history": [row.model_dump(mode="json") for row in history],
        "result": result.model_dump(mode="json"),
    }
    return run, job


def _cell(s: dict, digits: int = 5) -> str:
    if s["n"] == 0:
        return "-"
    return f"{s['median']:.{digits}g} [{s['min']:.{digits}g}–{s['max']:.{digits}g}]"


def _pct(s: dict) -> str:
    return "-" if s["n"] == 0 else f"{s['median']:.3f} [{s['min']:.3f}–{s['max']:.3f}]"


def _reached(evaluations: list[int | None]) -> str:
    reached = [e for e in evaluations if e is not None]
    median = f"{np.median(reached):.0f}" if reached else "-"
    return f"{median} ({len(reached)}/{len(evaluations)})"


def table(rows: list[dict], within: float = WITHIN) -> str:
    """The summary as a Markdown table: median [min–max] over the seeds."""
    lines = [
        "| controller | optimiser | best J | J over the lowest [%] | validation cost | validation over the lowest [%] "
        f"| evaluations to within {within:.1%} (reached) | diverged | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['controller']} | {LABELS[row['optimiser']]} | {_cell(row['best_cost'])} | "
            f"{_pct(row['excess_pct'])} | {_cell(row['validation_cost'])} | {_pct(row['validation_excess_pct'])} | "
            f"{_reached(row['evaluations_to_within'])} | {row['diverged_share']:.1%} | {row['wall_s']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def readable_log_axis(ax) -> None:
    """Log y with plain-number ticks, as many per decade as the panel's span needs (call after plotting)."""
    low, high = ax.get_ylim()
    decades = np.log10(high / low)
    if decades > 3:
        subs = (1.0,)
    elif decades > 1.5:
        subs = (1.0, 2.0, 5.0)
    elif decades > 0.5:
        subs = (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
    else:
        subs = (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0)
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(ticker.LogLocator(base=10, subs=subs, numticks=99))
    ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(ticker.NullFormatter())


def figure(runs: list[Run], path: Path, title: str) -> Path:
    """Per controller (a column): the median best J so far against evaluations per optimiser, with
    the min–max band of the seeds (top), and the same as excess [%] over the lowest J any run found
    (bottom, floored at FLOOR_PCT)."""
    controllers = list(dict.fromkeys(r.controller for r in runs))
    optimisers = list(dict.fromkeys(r.optimiser for r in runs))
    fig, axes = plt.subplots(2, len(controllers), figsize=(4.2 * len(controllers), 7), squeeze=False)
    for column, controller in enumerate(controllers):
        reference = min(r.best_cost for r in runs if r.controller == controller)
        for i, optimiser in enumerate(optimisers):
            group = [r for r in runs if r.controller == controller and r.optimiser == optimiser]
            grid, *curves = median_curve(group)
            excess = [np.maximum(100.0 * (c / reference - 1.0), FLOOR_PCT) for c in curves]
            for ax, (median, low, high) in zip(axes[:, column], (curves, excess), strict=True):
                ax.plot(grid, median, drawstyle="steps-post", color=f"C{i}", lw=1.6, label=LABELS[optimiser])
                ax.fill_between(grid, low, high, step="post", color=f"C{i}", alpha=0.12, lw=0)
        top, bottom = axes[:, column]
        top.set(title=controller, ylabel="best J so far (Eq. 12)")
        bottom.set(xlabel="evaluations", ylabel=f"best J over the lowest found [%] (floor {FLOOR_PCT:g})")
        for ax in (top, bottom):
            ax.set_yscale("log")
            readable_log_axis(ax)
            ax.grid(True, which="both", alpha=0.3)
        bottom.set_ylim(bottom=FLOOR_PCT / 1.5)
        top.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write(out: Path, runs: list[Run], jobs: list[dict], rows: list[dict], settings: dict) -> None:
    """runs.csv, summary.csv, table.md, convergence.png and (where `jobs` are given) record.json in `out`."""
    out.mkdir(parents=True, exist_ok=True)
    fields = [name for name in Run.__dataclass_fields__ if not name.startswith("curve_")]
    with open(out / "runs.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(asdict(r) for r in runs)
    figures = ("best_cost", "excess_pct", "validation_cost", "validation_excess_pct", "gap")
    stats = ("median", "q1", "q3", "min", "max", "n")
    extra = ("evaluations", "diverged_share", "wall_s", "at_bound", "non_monotone")
    with open(out / "summary.csv", "w", newline="") as f:
        writer = csv.writer(f)
        within = f"evaluations_to_within_{WITHIN:g}"
        writer.writerow(["controller", "optimiser", *(f"{a}_{b}" for a in figures for b in stats), within, *extra])
        for row in rows:
            reached = " ".join("-" if e is None else str(e) for e in row["evaluations_to_within"])
            values = [row[a][b] for a in figures for b in stats]
            writer.writerow([row["controller"], row["optimiser"], *values, reached, *(row[key] for key in extra)])
    (out / "table.md").write_text(table(rows))
    if jobs:
        record = {"settings": settings, "summary": rows, "runs": [asdict(r) for r in runs], "jobs": jobs}
        (out / "record.json").write_text(json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n")
    budget = f"population {settings['population']} × {settings['generations']} generations"
    title = f"Median of {len(settings['seeds'])} GA seeds (band: min–max), {budget}, default spiral"
    figure(runs, out / "convergence.png", title)


def benchmark(args) -> tuple[list[Run], list[dict], list[dict], float]:
    """Every job of the arguments, seeds outermost (so a change of the machine's load touches every
    optimiser alike); (runs, jobs, summary rows, total wall time [s])."""
    runs, jobs = [], []
    start = time.perf_counter()
    for seed in args.seeds:
        for controller in args.controllers:
            for optimiser in args.optimisers:
                run, job = run_one(controller, optimiser, seed, args)
                runs.append(run)
                jobs.append(job)
                if not args.quiet:
                    validation = "-" if run.validation_cost is None else f"{run.validation_cost:.5g}"
                    print(
                        f"  seed {seed} {controller:<11} {optimiser:<5} best J {run.best_cost:.5g}  validation "
                        f"{validation}  {run.evaluations} evals  {run.wall_s:.2f} s",
                        flush=True,
                    )
    return runs, jobs, summarise(runs), time.perf_counter() - start


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS), help="GA seeds (ga.seed)")
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=list(CONTROLLERS))
    parser.add_argument("--optimisers", nargs="+", choices=OPTIMISERS, default=list(OPTIMISERS))
    parser.add_argument("--population", type=int, default=100, help="population (λ for CMA-ES)")
    parser.add_argument("--generations", type=int, default=20, help="budget = population × generations")
    parser.add_argument("--duration", type=float, default=None, help="[s] simulate the spiral's head only")
    parser.add_argument("--engine", choices=sim.ENGINES, default="compiled")
    parser.add_argument("--out", type=Path, default=Path("out/optimisers"), help="directory of the record")
    parser.add_argument("--quiet", action="store_true", help="no line per job")
    parser.add_argument(
        "--from-record", type=Path, help="re-aggregate the jobs of a record.json this script wrote (none is run)"
    )
    return parser.parse_args(argv)


def from_record(path: Path) -> tuple[list[Run], list[dict], dict]:
    """(runs, jobs, settings) of a record.json this script wrote: its table and figure, re-aggregated."""
    record = json.loads(path.read_text())
    return [Run(**run) for run in record["runs"]], record["jobs"], record["settings"]


def main(argv=None) -> None:
    args = parse_args(argv)
    if args.from_record is not None:
        runs, jobs, settings = from_record(args.from_record)
        rows, wall = summarise(runs), settings["wall_s"]
        print(f"{len(runs)} jobs of {args.from_record}, re-aggregated (none run)")
    else:
        warm = {
            "scenario": {"engine": args.engine, "duration": 0.01},
            "ga": {"seed": 1, "population": 4, "generations": 1},
        }
        workers.run(workers.validate_spec(warm))  # compile (or load from the numba cache) outside the timing
        print(
            f"{len(args.seeds) * len(args.controllers) * len(args.optimisers)} jobs: {args.optimisers} × "
            f"{args.controllers} × seeds {args.seeds}, population {args.population} × {args.generations} "
            f"generations, engine {args.engine}"
        )
        load_before = os.getloadavg()
        runs, jobs, rows, wall = benchmark(args)
        settings = {
            **{key: value for key, value in vars(args).items() if key not in ("out", "quiet", "from_record")},
            "wall_s": wall,
            "load_average_1min": [load_before[0], os.getloadavg()[0]],  # before and after: was the machine shared?
            "versions": software_versions(),
            "python": platform.python_version(),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        }
    write(args.out, runs, jobs, rows, settings)
    print()
    print(table(rows), end="")
    print(f"\ntotal wall time {wall:.1f} s for {len(runs)} jobs; record in {args.out}")


if __name__ == "__main__":
    main()
