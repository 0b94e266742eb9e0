"""The full study's wall time, estimated: its jobs counted from the plan (`report.study.Study()`),
each priced by a per-job time measured here on a few real jobs of the plan's budget, run side by side
in as many processes as the study would use.

    python benchmarks/study_estimate.py [--processes 2] [--repeats 2] [--operating 0.05]

The count follows the study's order (`report.study.parts.first_conditions`, the search's
refinements, the operating point, equal effort and sensitivity) and drops the jobs two parts share
(a spec tuned once serves both: the search's grid at the map's σ, the operating point's spiral GA
seed 1 at a searched σ). Two things the plan cannot count are priced from a record (`--like`, default
the committed one): the pilots run again in a wider box (the record's share of conditions that widened,
applied to every part), and the σ the search's rule rejects (`--rejected`, each costing the four
controllers' jobs of half the operating point's GA seeds, as the seeds are added one at a time until
a run diverges). The measurement is a spiral
job and a random-path job of the plan's population and generations; every path but the random one
is as long as the spiral. The machine's load average is printed beside: the per-job time is what
this machine gives now, not on an idle one.
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import time
from pathlib import Path

from report.study import Study
from report.study.jobs import JobCache, ProcessTuning, spec_key, tune_specs
from report.study.parts import first_conditions
from report.study.plan import VARIANTS, Condition
from report.study.search import SEARCH_VARIANTS
from sim.path_length import path_length


def jobs(study: Study, operating: float) -> dict[str, list[dict]]:
    """Part -> the specs it adds (those an earlier part already tuned left out)."""
    seen: set[str] = set()
    out: dict[str, list[dict]] = {}

    def add(part: str, wanted) -> None:
        for c, n in wanted:
            for seed in range(1, n + 1):
                spec = study.spec(c, ga_seed=seed)
                key = spec_key(spec)
                if key not in seen:
                    seen.add(key)
                    out.setdefault(part, []).append(spec)

    add("first (map, search grid, random, friction)", first_conditions(study))
    refined = [operating * 0.8, operating * 1.2, operating * 0.9, operating * 1.1][: 2 * study.search_steps]
    add(
        "search refinements",
        [
            (Condition(part="search", variant=v, path="spiral", noise_std=s), 1)
            for s in refined
            for v in SEARCH_VARIANTS
        ],
    )
    keys = [v.key for v in VARIANTS] + list(study.extra_variants)
    add(
        "operating point",
        [
            (Condition(part="operating", variant=k, path=p, noise_std=operating), study.seeds_at(operating, operating))
            for p in study.paths
            for k in keys
        ],
    )
    add(
        "search at the operating point",
        [(Condition(part="search", variant=v, path="spiral", noise_std=operating), 1) for v in SEARCH_VARIANTS],
    )
    later = [
        (Condition(part="effort", variant=k, path="spiral", noise_std=operating, torque_rms_max=1.0), study.ga_seeds)
        for k in SEARCH_VARIANTS
    ]
    later += [
        (
            Condition(
                part="sensitivity", variant=k, path="spiral", noise_std=operating, setting=(("delay_samples", 3),)
            ),
            study.ga_seeds,
        )
        for k in SEARCH_VARIANTS
    ]
    add("equal effort and sensitivity", later)
    return out


def widened_share(record: Path) -> float:
    """The share of a record's conditions whose pilot ran again in a wider box."""
    data = json.loads(gzip.decompress(record.read_bytes()))
    return sum(len(c["superseded"]) for c in data["conditions"]) / len(data["conditions"])


def seconds(spec: dict) -> float:
    """[s] the simulated length of a job's path."""
    scenario = spec["scenario"]
    return scenario.get("duration") or path_length(scenario["trajectory"], scenario.get("trajectory_params") or {})


def measure(study: Study, processes: int, repeats: int) -> dict[str, tuple[float, float]]:
    """Path -> ([s] wall time of the batch per job, the pool's start and the kernel's load in each
    process included; [s] the tuners' own time per job, divided by the jobs side by side), the
    spiral's and the random path's, `processes` jobs side by side."""
    out = {}
    for path in ("spiral", "random"):
        variants = ("pid", "model_based", "fic", "observer_pd")
        specs = [
            study.spec(Condition(part="map", variant=variants[i % len(variants)], path=path, noise_std=1e-2), ga_seed=1)
            for i in range(processes * repeats)
        ]
        start = time.perf_counter()
        done = tune_specs(
            specs, backend=ProcessTuning(processes), cache=JobCache(None), log=lambda line: None, what=path
        )
        wall = (time.perf_counter() - start) / len(specs)
        own = sum(job.history[-1]["elapsed_s"] for job in done) / len(specs) / processes
        out[path] = (wall, own)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--repeats", type=int, default=1, help="jobs per process and path in the measurement")
    parser.add_argument("--operating", type=float, default=0.05, help="[rad] the σ assumed for the operating point")
    parser.add_argument("--like", type=Path, default=Path("docs/results/study.json.gz"), help="a study record")
    parser.add_argument("--rejected", type=int, default=3, help="σ the search's rule rejects before it accepts one")
    args = parser.parse_args()
    study = Study()
    parts = jobs(study, args.operating)
    share = widened_share(args.like)
    print(f"{share:.2f} pilots run again per condition ({args.like}); {args.rejected} σ rejected")
    spiral = study.spec(Condition(part="search", variant="pid", path="spiral", noise_std=args.operating), ga_seed=1)
    for part, specs in list(parts.items()):
        conditions = len({json.dumps(s["scenario"], sort_keys=True) + s["controller"] for s in specs})
        parts[part] = specs + [specs[i % len(specs)] for i in range(round(share * conditions))]
    parts["σ rejected by the search's rule"] = [spiral] * (
        args.rejected * len(SEARCH_VARIANTS) * round(study.ga_seeds_operating / 2)
    )
    load = os.getloadavg()
    print(f"load average before: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {os.cpu_count()} cores")
    measured = measure(study, args.processes, args.repeats)
    for path, (wall, own) in measured.items():
        print(
            f"{path}: {wall:.1f} s of wall time per job with the pool's start, {own:.1f} s of the tuners' own "
            f"({args.processes} side by side; population {study.population}, {study.generations} generations)"
        )
    totals = [0.0, 0.0]
    for part, specs in parts.items():
        long = sum(seconds(s) > 2.0 for s in specs)
        costs = [long * measured["random"][i] + (len(specs) - long) * measured["spiral"][i] for i in (0, 1)]
        totals = [a + b for a, b in zip(totals, costs, strict=True)]
        print(f"{part}: {len(specs)} jobs ({long} on the random path), {costs[1] / 60:.1f} to {costs[0] / 60:.1f} min")
    count = sum(len(s) for s in parts.values())
    print(
        f"{count} jobs: {totals[1] / 60:.0f} to {totals[0] / 60:.0f} min of tuning (the tuners' own time to the "
        f"batch's wall time); load average after: {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
