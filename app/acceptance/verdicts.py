"""The verdict lines of an acceptance report: each check against the thresholds the engineer gives.

The defaults, 6 dB of gain margin and 45° of phase margin, are the common practice of flight
control, where they were written down as requirements (MIL-F-9490D, 1975, its table of stability
margins: 6 dB and 45° for the loops' lower modes), and of the classical texts (Ogata, Modern Control
Engineering: a gain margin above 6 dB and a phase margin of 30-60°). docs/api.md, "Acceptance
report", cites them.
"""

from __future__ import annotations

import dataclasses
import math

from sim.margins.disk import disk_gain_db, disk_phase_deg

from .sheet import Sheet

__all__ = ["Verdict", "verdicts", "DEFAULT_MIN_GM_DB", "DEFAULT_MIN_PM_DEG", "MARGIN_LIMITS", "limit_text"]

DEFAULT_MIN_GM_DB = 6.0
DEFAULT_MIN_PM_DEG = 45.0

MARGIN_LIMITS = {
    "disk_gain_margin_min_db": ("disk_gain_margin_db", "disk gain margin", " dB"),
    "disk_phase_margin_min_deg": ("disk_phase_margin_deg", "disk phase margin", "°"),
}
"""The job's margin constraints (lower limits): name -> (the reported margin's field, what it is, its
unit as printed). The other constraints are upper limits."""


@dataclasses.dataclass(frozen=True)
class Verdict:
    """One check: what is checked, the value found (text), the requirement (text), passed (None: not decidable)."""

    check: str
    value: str
    required: str
    passed: bool | None

    @property
    def word(self) -> str:
        return {True: "PASS", False: "FAIL", None: "n/a"}[self.passed]


def _db(value: float | None) -> str:
    return "∞ dB" if value is None or math.isinf(value) else f"{value:.3f} dB"


def _deg(value: float | None) -> str:
    return "none (no crossover)" if value is None else f"{value:.3f}°"


def limit_text(name: str, limit: float) -> str:
    """A constraint of the spec as the report prints it: `name ≥ limit unit` for a margin, `name ≤ limit` else."""
    if name in MARGIN_LIMITS:
        return f"{name} ≥ {limit:g}{MARGIN_LIMITS[name][2]}"
    return f"{name} ≤ {limit:g}"


def _margin_constraints(sheet: Sheet) -> list[Verdict]:
    """A verdict per margin constraint of the job: its reported margin against the job's own limit."""
    limits = {
        k: v for k, v in (sheet.job["spec"].get("constraints") or {}).items() if k in MARGIN_LIMITS and v is not None
    }
    out = []
    m = sheet.margins
    for name, limit in limits.items():
        field, what, unit = MARGIN_LIMITS[name]
        check = f"job's margin constraint {name}: the reported {what} (worst joint and pose)"
        if m is None:
            out.append(Verdict(check, "not computed", f"≥ {limit:g}{unit}", None))
        elif not m["stable"]:
            out.append(Verdict(check, "none: the linearised loop is unstable", f"≥ {limit:g}{unit}", False))
        else:
            value = m[field]
            shown = _db(value) if unit == " dB" else _deg(value)
            passed = _at_least(value, limit, none_passes=unit == " dB")
            out.append(Verdict(check, shown, f"≥ {limit:g}{unit}", passed))
    return out


def _at_least(value: float | None, limit: float, *, none_passes: bool) -> bool:
    if value is None:
        return none_passes
    return value >= limit


def verdicts(sheet: Sheet, *, min_gm_db: float, min_pm_deg: float) -> list[Verdict]:
    """The checks of `sheet` against `min_gm_db` [dB] and `min_pm_deg` [deg], in the report's order."""
    out = [
        Verdict(
            "stays stable on the nonlinear plant (job's scenario)",
            "diverged" if sheet.figures["diverged"] else "did not diverge",
            "no divergence",
            not sheet.figures["diverged"],
        ),
        Verdict(
            "job's constraints",
            "met" if sheet.figures.get("feasible") else "missed",
            "every constraint of the spec met",
            bool(sheet.figures.get("feasible")),
        ),
        *_margin_constraints(sheet),
    ]
    m = sheet.margins
    if m is None:
        out.append(Verdict("stability margins", "not computed", "computed", None))
        return out
    out.append(
        Verdict(
            "linearised loop stable at every pose",
            f"largest spectral radius {m['spectral_radius_max']:.6f}",
            "< 1",
            bool(m["stable"]),
        )
    )
    if not m["stable"]:
        return out
    joints = m["per_joint"] or []
    gm = [j["gain_margin_db"] for j in joints]
    pm = [j["phase_margin_deg"] for j in joints]
    worst_gm = min((v for v in gm if v is not None), default=None)
    worst_pm = min((v for v in pm if v is not None), default=None)
    multi = m["multiloop_disk_margin"]
    multi_gm = float(disk_gain_db(multi)) if multi is not None else None
    multi_pm = float(disk_phase_deg(multi)) if multi is not None else None
    gm_text, pm_text = f"≥ {min_gm_db:g} dB", f"≥ {min_pm_deg:g}°"
    out += [
        Verdict(
            "disk gain margin, one loop at a time (worst joint and pose)",
            _db(m["disk_gain_margin_db"]),
            gm_text,
            _at_least(m["disk_gain_margin_db"], min_gm_db, none_passes=True),
        ),
        Verdict(
            "disk phase margin, one loop at a time (worst joint and pose)",
            _deg(m["disk_phase_margin_deg"]),
            pm_text,
            _at_least(m["disk_phase_margin_deg"], min_pm_deg, none_passes=False),
        ),
        Verdict(
            "classical gain margin (worst joint)",
            _db(worst_gm),
            gm_text,
            _at_least(worst_gm, min_gm_db, none_passes=True),
        ),
        Verdict(
            "classical phase margin (worst joint)",
            _deg(worst_pm),
            pm_text,
            _at_least(worst_pm, min_pm_deg, none_passes=True),
        ),
        Verdict(
            "multi-loop disk gain margin, all six loops at once (μ bound)",
            _db(multi_gm),
            gm_text,
            _at_least(multi_gm, min_gm_db, none_passes=True),
        ),
        Verdict(
            "multi-loop disk phase margin, all six loops at once (μ bound)",
            _deg(multi_pm),
            pm_text,
            _at_least(multi_pm, min_pm_deg, none_passes=False),
        ),
    ]
    curves = sheet.curves
    if curves is not None and curves.control_alpha is not None:
        value = curves.control_gain_db
        out.append(
            Verdict(
                "python-control multi-loop disk gain margin at the worst pose",
                _db(value),
                gm_text,
                _at_least(value, min_gm_db, none_passes=True),
            )
        )
    drift = sheet.drift
    if drift is not None:
        runs = [*drift["factors"], drift["extra_delay"]]
        bad = [f"k = {r['k']}" if "k" in r else f"+{r['samples']} sample(s)" for r in runs if r["diverged"]]
        factors = ", ".join(f"{r['k']:g}" for r in drift["factors"])
        out.append(
            Verdict(
                f"gain drift (k = {factors}) and one more sample of delay",
                "diverged at " + ", ".join(bad) if bad else "no run diverged",
                "no divergence",
                not bad,
            )
        )
    return out
