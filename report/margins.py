"""docs/model.md's two tables of stability margins, generated: `python -m report.margins` rewrites them
between their markers.

(a) `boundary`: per controller, the shipped gains of a default job (the committed study's for the
paper's four, its tuning of the default spiral at σ = 1e-3 rad; docs/computed_torque's for computed
torque), the linear prediction (k_max, the delay margin, each with the frozen pose that limits
it) beside the nonlinear plant's own boundary at that pose held (`sim.margins.boundary`) and on the
moving path (not a check: reported beside). (b) `margins`: the margins of the paper's Table 4
gains and of the committed study's shipped gains on the spiral, at σ = 1e-3 rad and at its
operating point, each on its job's nominal scenario.
"""

from __future__ import annotations

import gzip
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import sim
from sim.engines.rounding import fingerprint
from sim.margins import loop_margins
from sim.margins.boundary import (
    LONG_DURATION,
    delay_boundary,
    factor_boundary,
    held_path,
    limiting_poses,
    unstable_with_delays,
)
from workers.spec.jobspec import JobSpec
from workers.tuning.scenarios import build_scenario

from .study import shipped
from .study.paper import PAPER_CONTROLLERS, TABLE_4

__all__ = ["STUDY", "COMPUTED_TORQUE", "MODEL", "default_jobs", "boundary_rows", "margin_rows", "tables", "write"]

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "docs" / "results" / "study.json.gz"
COMPUTED_TORQUE = ROOT / "docs" / "computed_torque" / "record.json"
MODEL = ROOT / "docs" / "model.md"

DEFAULT_NOISE = 1e-3
"""[rad] the default job's σ, whose tuning of the spiral gives table (a)'s gains."""

MARKERS = {
    "boundary": ("<!-- margins-boundary:start -->", "<!-- margins-boundary:end -->"),
    "margins": ("<!-- margins-gains:start -->", "<!-- margins-gains:end -->"),
}


class Gains(SimpleNamespace):
    """label: what the gains are; scenario: the `sim.Scenario` they ran on; gains: name -> (6,) [SI]."""


def _study() -> dict:
    with gzip.open(STUDY, "rt") as handle:
        return json.load(handle)


def _shipped(record: dict, part: str, noise: float) -> dict[str, dict]:
    """variant -> the shipped job (spec, result) of the study's `part` on the spiral at σ = `noise`."""
    jobs = {job["result"]["spec_hash"]: job for job in record["jobs"]}
    out = {}
    for entry in record["conditions"]:
        condition = entry["condition"]
        if condition["part"] != part or condition["path"] != "spiral" or condition["noise_std"] != noise:
            continue
        if condition["setting"] or condition["torque_rms_max"] is not None:
            continue
        tuned = [jobs[key] for key in entry["jobs"]]
        # the study's own choice: report.study.shipped reads only each job's result
        best = shipped(SimpleNamespace(jobs=[SimpleNamespace(result=job["result"]) for job in tuned]))
        out[condition["variant"]] = tuned[best]
    return out


def _gains_of(job: dict, label: str) -> Gains:
    scenario = build_scenario(JobSpec.model_validate(job["spec"]))
    return Gains(
        label=label, scenario=scenario, gains={k: np.asarray(v, dtype=float) for k, v in job["result"]["gains"].items()}
    )


def default_jobs() -> dict[str, Gains]:
    """controller -> the shipped gains of a default job: the study's GA seeds on the default spiral at
    σ = 1e-3 rad for the paper's four, docs/computed_torque's GA seeds 11-13 in its default box for
    computed torque; shipped: the lowest mean validation cost (`report.study.shipped`)."""
    out = {
        name: _gains_of(job, f"study, spiral, σ = {DEFAULT_NOISE:g} rad, GA seed {job['spec']['ga']['seed']}")
        for name, job in _shipped(_study(), "map", DEFAULT_NOISE).items()
        if name in sim.names.CONTROLLERS
    }
    record = json.loads(COMPUTED_TORQUE.read_text())
    runs = [run for run in record["comparison"] if run["variant"] == "computed_torque"]
    best = shipped(SimpleNamespace(jobs=[SimpleNamespace(result=run["result"]) for run in runs]))
    out["computed_torque"] = _gains_of(runs[best], f"docs/computed_torque, GA seed {runs[best]['seed']}")
    return {name: out[name] for name in sim.names.CONTROLLERS if name in out}


def _one(gains: Gains) -> dict:
    (margins,) = loop_margins(None, gains.scenario, gains.scenario.controller, gains.gains)
    return margins


def boundary_rows(jobs: dict[str, Gains] | None = None) -> list[dict]:
    """Table (a)'s rows, one per controller of `jobs` (default: `default_jobs()`): the linear k_max and
    delay margin with their limiting poses' times, the nonlinear boundaries at those poses held and on
    the moving path (`sim.margins.boundary`)."""
    rows = []
    for name, job in (jobs or default_jobs()).items():
        scenario, gains = job.scenario, job.gains
        margins = _one(job)
        k_max, delay = margins["gain_factor_range"][1], margins["delay_margin_samples"]
        poses = limiting_poses(scenario, gains, margins)
        held_k = scenario.replace(trajectory=held_path(poses["factor"][1], scenario.sample_time))
        held_d = scenario.replace(trajectory=held_path(poses["delay"][1], scenario.sample_time))
        long_d = scenario.replace(trajectory=held_path(poses["delay"][1], scenario.sample_time, LONG_DURATION))
        at_margin, past_margin = unstable_with_delays(long_d, gains, (delay, delay + 1))
        rows.append(
            {
                "controller": name,
                "label": job.label,
                "k_max": k_max,
                "k_time": poses["factor"][0],
                "k_held": factor_boundary(held_k, gains, guess=k_max).factor,
                "k_moving": factor_boundary(scenario, gains, guess=k_max).factor,
                "delay_margin": delay,
                "delay_time": poses["delay"][0],
                "delay_held": delay_boundary(held_d, gains, most=delay + 2),
                # the long run tries only the margin and one sample past it
                "long_at_margin": bool(at_margin),
                "long_past_margin": bool(past_margin),
                "delay_moving": delay_boundary(scenario, gains, most=delay + 2),
            }
        )
    return rows


def _paper() -> dict[str, Gains]:
    out = {}
    for name, (label, spec) in PAPER_CONTROLLERS.items():
        scenario = build_scenario(JobSpec.model_validate(spec))
        out[name] = Gains(label=f"paper's Table 4 ({label})", scenario=scenario, gains=TABLE_4[name])
    return out


def margin_rows() -> list[dict]:
    """Table (b)'s rows: per controller of the paper's four, the margins (`loop_margins`' dict, with
    `label` and `controller`) of its Table 4 gains and of the study's shipped gains on the spiral at
    σ = 1e-3 rad and at the operating point."""
    record = _study()
    operating = record["operating_noise"]
    sources = [
        _paper(),
        {
            name: _gains_of(job, f"study, σ = {DEFAULT_NOISE:g} rad")
            for name, job in _shipped(record, "map", DEFAULT_NOISE).items()
        },
        {
            name: _gains_of(job, f"study, σ = {operating:g} rad")
            for name, job in _shipped(record, "operating", operating).items()
        },
    ]
    rows = []
    for name in sim.names.PAPER_CONTROLLERS:
        for source in sources:
            if name in source:
                rows.append({"controller": name, "label": source[name].label, **_one(source[name])})
    return rows


def _number(value, digits: int = 3) -> str:
    if value is None:
        return "∞"
    return f"{value:.{digits}g}"


def _long(row: dict) -> str:
    """The long run's first unstable delay: the margin + 1 where it is stable at the margin and unstable
    one sample past it, else which side it falls on."""
    if row["long_at_margin"]:
        return f"≤ {row['delay_margin']}"
    return str(row["delay_margin"] + 1) if row["long_past_margin"] else f"> {row['delay_margin'] + 1}"


def _boundary_table(rows: list[dict]) -> str:
    lines = [
        "| controller | gains | k_max (linear) | its pose [s] | k held | held / k_max | k moving path "
        f"| delay margin [samples] | its pose [s] | first unstable delay, held 3 s | held {LONG_DURATION:g} s "
        "| moving path |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        title = sim.controllers.REGISTRY[r["controller"]].title
        ratio = "—" if r["k_max"] is None else f"{r['k_held'] / r['k_max']:.3f}"
        lines.append(
            f"| {title} | {r['label']} | {_number(r['k_max'], 4)} | {r['k_time']:.1f} | {_number(r['k_held'], 4)} "
            f"| {ratio} | {_number(r['k_moving'], 3)} | {r['delay_margin']} | {r['delay_time']:.1f} "
            f"| {r['delay_held'] if r['delay_held'] is not None else '—'} | {_long(r)} "
            f"| {r['delay_moving'] if r['delay_moving'] is not None else '—'} |"
        )
    # the bisections decide stable or not near a threshold, where the engine's last bits can tip them
    lines.append(f"{_ROUNDING_NOTE}{fingerprint()} -->")
    return "\n".join(lines)


_ROUNDING_NOTE = "<!-- computed where sim.engines.rounding.fingerprint() is "


def recorded_rounding(table: str) -> str | None:
    """The engine's fingerprint where a boundary table of docs/model.md was computed (None: not said)."""
    for line in table.splitlines():
        if line.startswith(_ROUNDING_NOTE):
            return line.removeprefix(_ROUNDING_NOTE).removesuffix(" -->")
    return None


def _margins_table(rows: list[dict]) -> str:
    lines = [
        "| controller | gains | ρ max | disk margin | disk GM [dB] | disk PM [deg] | multi-loop bound "
        "| k range | delay margin [samples] | worst pose [s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        title = sim.controllers.REGISTRY[r["controller"]].title
        if not r["stable"]:
            rho, worst = r["spectral_radius_max"], r["worst_time"]
            lines.append(f"| {title} | {r['label']} | {rho:.6f} | unstable | | | | | | {worst:.1f} |")
            continue
        k_min, k_max = r["gain_factor_range"]
        lines.append(
            f"| {title} | {r['label']} | {r['spectral_radius_max']:.6f} | {r['disk_margin']:.3f} "
            f"| {_number(r['disk_gain_margin_db'], 3)} | {r['disk_phase_margin_deg']:.1f} "
            f"| {r['multiloop_disk_margin']:.3f} | [{_number(k_min, 3)}, {_number(k_max, 3)}] "
            f"| {r['delay_margin_samples']} | {r['worst_time']:.1f} |"
        )
    return "\n".join(lines)


def tables() -> dict[str, str]:
    """marker name -> the table's markdown, computed afresh."""
    return {"boundary": _boundary_table(boundary_rows()), "margins": _margins_table(margin_rows())}


def between(text: str, name: str) -> str:
    """What docs text holds between the markers of table `name`."""
    start, end = MARKERS[name]
    if start not in text or end not in text:
        raise ValueError(f"docs/model.md has no markers {start} … {end}")
    return text.split(start, 1)[1].split(end, 1)[0].strip("\n")


def write(path: Path = MODEL, computed: dict[str, str] | None = None) -> None:
    """Rewrite each table of `computed` (default: `tables()`) between its markers in `path`."""
    computed = computed or tables()
    text = path.read_text()
    for name, table in computed.items():
        start, end = MARKERS[name]
        before, rest = text.split(start, 1) if start in text else (None, None)
        if before is None or end not in rest:
            raise ValueError(f"{path.name} has no markers {start} … {end}")
        text = before + start + "\n" + table + "\n" + end + rest.split(end, 1)[1]
    path.write_text(text)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    write(Path(args[0]) if args else MODEL)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
