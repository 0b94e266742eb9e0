"""The report's sections as plain data (title, paragraphs, tables, figures), which the page and the
PDF both render, so that the two hold the same sections and the same numbers."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .sheet import Sheet
from .verdicts import Verdict, limit_text

__all__ = ["Table", "Section", "sections", "SECTION_TITLES", "number"]

SECTION_TITLES = (
    "Goals and provenance",
    "Verdicts",
    "Convergence",
    "Gains per joint",
    "Tracking and torque",
    "Saturation",
    "Validation",
    "Stability margins",
    "Multi-loop disk margin: python-control beside the batched bound",
    "Gain drift",
)
"""Every report has these sections, in this order (a section without data says so)."""


@dataclasses.dataclass(frozen=True)
class Table:
    head: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    name: str = ""


@dataclasses.dataclass(frozen=True)
class Section:
    """title; key (the HTML id); parts: str (a paragraph), Table, or ("figure", name)."""

    title: str
    key: str
    parts: tuple[Any, ...]


def number(value, digits: int = 6) -> str:
    """A figure as the report prints it: `digits` significant digits, — for none, ∞ for inf."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    value = float(value)
    if math.isinf(value):
        return "∞"
    if math.isnan(value):
        return "—"
    return f"{value:.{digits}g}"


def _key(title: str) -> str:
    return title.lower().split(":")[0].replace(" ", "-")


def _goals(sheet: Sheet) -> tuple:
    job, spec = sheet.job, sheet.job["spec"]
    s, p = spec["scenario"], sheet.job["provenance"]
    constraints = {k: v for k, v in (spec.get("constraints") or {}).items() if v is not None}
    objective = spec.get("objective") or {"kind": "eq12"}
    rows = [
        ("job", f"{job['id']} ({job['status']})"),
        ("gains reported", sheet.which),
        ("controller", f"{spec['controller']} ({spec['layout']} gains)"),
        ("path", f"{s['trajectory']} {s.get('trajectory_params') or ''}".strip()),
        ("sample time, noise σ, seed", f"{s['sample_time']} s, {s['noise_std']} rad, {s['seed']}"),
        ("objective", objective.get("kind", "eq12")),
        ("constraints", ", ".join(limit_text(k, v) for k, v in constraints.items()) or "none"),
        (
            "optimiser",
            f"{(spec.get('algorithm') or {}).get('name', 'ga')}, population {spec['ga']['population']}, "
            f"{spec['ga']['generations']} generations, seed {spec['ga']['seed']}",
        ),
        ("spec hash", job["spec_hash"]),
        ("robot digest", str(p.get("robot_digest", "—"))),
        ("model robot digest", str(p.get("model_robot_digest") or "— (the plant itself)")),
        ("versions", ", ".join(f"{k} {v}" for k, v in p.items() if k not in ("robot_digest", "model_robot_digest"))),
        ("machine (this report)", ", ".join(f"{k} {v}" for k, v in sheet.machine.items())),
        ("created, finished", f"{job['created_at']}, {job['finished_at'] or '—'}"),
    ]
    parts: list[Any] = [Table(("field", "value"), tuple(rows), "goals")]
    if job["warnings"]:
        parts.append("Warnings: " + " ".join(job["warnings"]))
    return tuple(parts)


def _verdicts(verdicts: list[Verdict]) -> tuple:
    rows = tuple((v.word, v.check, v.value, v.required) for v in verdicts)
    failed = sum(v.passed is False for v in verdicts)
    line = "Every check passes." if not failed else f"{failed} check(s) fail."
    return (line, Table(("verdict", "check", "found", "required"), rows, "verdicts"))


def _gains(sheet: Sheet) -> tuple:
    rows = tuple((name, *(number(v) for v in values)) for name, values in sheet.gains.items())
    return ("Gains in SI units per joint.", Table(("gain", *(f"joint {j}" for j in range(1, 7))), rows, "gains"))


def _tracking(sheet: Sheet) -> tuple:
    f = sheet.figures
    rows = (
        ("J (Eq. 12)", number(f["cost"], 10)),
        ("e_MS (Eq. 13) [deg²]", number(f["e_ms"], 10)),
        ("diverged", number(f["diverged"])),
        ("effort E", number(f["effort"])),
        ("torque peak per joint [N·m]", ", ".join(number(v, 5) for v in f["torque_peak"])),
        ("torque RMS per joint [N·m]", ", ".join(number(v, 5) for v in f["torque_rms"])),
    )
    note = (
        "The job's figures (as stored); the curves re-simulate the gains on the job's nominal scenario "
        "(as `hexarot-tune plot` does)."
    )
    return (note, Table(("figure", "value"), rows, "figures"), ("figure", "tracking"), ("figure", "torque"))


def _saturation(sheet: Sheet) -> tuple:
    tau, limit = sheet.series["tau"], sheet.series["tau_max"]
    if not math.isfinite(limit):
        return (
            f"τ_max is infinite: nothing saturates. Share of samples clipped: {number(sheet.figures['saturation'])}.",
        )
    with np.errstate(invalid="ignore"):
        at = np.abs(tau) >= limit * (1.0 - 1e-12)
    shares = np.nanmean(at, axis=0)
    rows = (("share of samples at τ_max", *(f"{100.0 * s:.2f} %" for s in shares)),)
    text = (
        f"τ_max = {number(limit)} N·m. Share of the job's samples with any joint's command clipped: "
        f"{number(sheet.figures['saturation'])} (the job's figure)."
    )
    return (text, Table(("", *(f"joint {j}" for j in range(1, 7))), rows, "saturation"))


def _validation(sheet: Sheet) -> tuple:
    v = sheet.validation
    if not v:
        return ("No validation: the job names no held-out noise seeds.",)
    rows = tuple((str(seed), number(cost, 10)) for seed, cost in zip(v["noise_seeds"], v["costs"], strict=False))
    text = f"J on the held-out noise seeds: mean {number(v['mean'], 10)}"
    if v.get("gap") is not None:
        text += f", gap to the tuning J {number(v['gap'])}"
    return (text + ".", Table(("noise seed", "J"), rows, "validation"))


def _margins(sheet: Sheet) -> tuple:
    m = sheet.margins
    if m is None:
        return ("Not computed.",)
    if not m["stable"]:
        return (
            "The linearised loop is unstable "
            f"(largest spectral radius {number(m['spectral_radius_max'])}): no margins.",
        )
    k = m["gain_factor_range"]
    rows = (
        ("disk margin α (worst joint and pose)", number(m["disk_margin"])),
        ("disk gain margin [dB]", number(m["disk_gain_margin_db"])),
        ("disk phase margin [deg]", number(m["disk_phase_margin_deg"])),
        ("worst pose t [s]", number(m["worst_time"])),
        ("multi-loop disk margin α (μ bound)", number(m["multiloop_disk_margin"])),
        ("loop-gain factor range", f"[{number(k[0])}, {number(k[1])}]"),
        ("delay margin [samples]", number(m["delay_margin_samples"])),
        ("largest spectral radius", number(m["spectral_radius_max"])),
        ("method", m["method"]),
    )
    joints = tuple(
        (
            str(j["joint"]),
            number(j["disk_margin"]),
            number(j["disk_gain_margin_db"]),
            number(j["disk_phase_margin_deg"]),
            number(j["gain_margin_db"]),
            number(j["phase_margin_deg"]),
        )
        for j in m["per_joint"]
    )
    parts: list[Any] = [
        "The linearised loop, broken at the plant input (the six torque loops), "
        "frozen at poses along the nominal path.",
        Table(("margin", "value"), rows, "margins"),
        Table(
            ("joint", "disk α", "disk gain [dB]", "disk phase [deg]", "gain margin [dB]", "phase margin [deg]"),
            joints,
            "per-joint",
        ),
    ]
    if sheet.curves is not None:
        parts += [("figure", "margin_frequency"), ("figure", "margin_path")]
    return tuple(parts)


def _multiloop(sheet: Sheet) -> tuple:
    m, c = sheet.margins, sheet.curves
    if m is None or not m["stable"] or c is None:
        return ("No multi-loop margin: the loop has no margins.",)
    rows = [("batched (sim.margins, worst over the poses, D-scaled μ bound)", number(m["multiloop_disk_margin"]))]
    rows.append(("batched at the worst pose, on the grid", number(float(np.min(c.multi_alpha)))))
    rows.append(
        (
            "python-control at the worst pose, on the grid",
            number(c.control_margin) if c.control_alpha is not None else "— (" + c.control_note + ")",
        )
    )
    return (
        f"Both lower-bound the disk margin with all six loops varied at once. {c.control_note}.",
        Table(("computed by", "multi-loop disk margin α"), tuple(rows), "multiloop"),
    )


def _drift(sheet: Sheet) -> tuple:
    d = sheet.drift
    if d is None:
        return ("Not computed.",)
    runs = [("nominal (k = 1)", d["nominal"])] + [(f"k = {r['k']:g}", r) for r in d["factors"]]
    runs.append((f"+{d['extra_delay']['samples']} sample(s) of delay", d["extra_delay"]))
    rows = tuple((label, number(r["J"], 8), number(r["e_ms"], 8), number(r["diverged"])) for label, r in runs)
    return (
        "J and e_MS on the nonlinear plant with the loop gains times k, and with one more sample of delay.",
        Table(("run", "J", "e_MS [deg²]", "diverged"), rows, "drift"),
    )


def sections(sheet: Sheet, verdicts: list[Verdict]) -> list[Section]:
    """The report's sections, `SECTION_TITLES` in order."""
    parts = [
        _goals(sheet),
        _verdicts(verdicts),
        (("figure", "convergence"),),
        _gains(sheet),
        _tracking(sheet),
        _saturation(sheet),
        _validation(sheet),
        _margins(sheet),
        _multiloop(sheet),
        _drift(sheet),
    ]
    return [Section(title, _key(title), part) for title, part in zip(SECTION_TITLES, parts, strict=True)]
