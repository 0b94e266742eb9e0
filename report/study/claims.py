"""The paper's claims, each tested on this plant: at the operating point, and where in the ranking
map it holds (`claims_table`).

A claim about two controllers holds where their paired difference over GA seeds (the tuning
outcome) favours the claimed one: its 95 % interval excludes zero in the claimed direction, or only
the other one diverged (`report.study.stats`); it is contradicted where the same favours the other
one, and is unresolved otherwise. The end-effector claims (Fig. 11) are paired over the evaluation
seeds of the shipped gains.
"""

from __future__ import annotations

import math

import numpy as np

from ..tables import Table
from . import findings as f
from .plan import VARIANTS
from .run import StudyResult, select
from .stats import finite_mean, paired_difference

__all__ = ["claims_table", "end_effector_table", "PAIR_CLAIMS"]

PAIR_CLAIMS = (
    ("spiral", "model_based", "observer_pd", "model-based beats observer-PD on the spiral", "7 (or 4) vs 12"),
    ("spiral", "observer_pd", "fic", "observer-PD beats the FIC on the spiral", "12 vs 20"),
    ("spiral", "fic", "pid", "the FIC beats PID on the spiral", "20 vs 55"),
    ("square", "observer_pd", "pid", "observer-PD beats PID on the square", "52 vs 78"),
    ("square", "model_based", "observer_pd", "model-based beats observer-PD on the square", "best on both paths"),
)
"""(path, A, B, the claim "A beats B", the paper's figures [deg²])."""

_VERDICT = {"A": "holds", "B": "contradicted", "tie": "unresolved"}


def _joint(verdicts: set[str]) -> str:
    if verdicts == {"holds"}:
        return "holds"
    return "contradicted" if "contradicted" in verdicts else "unresolved"


def _where(result: StudyResult, path: str, a: str, b: str) -> str:
    held = [
        f"{s:g}"
        for s in result.study.map_noise
        if path in result.study.map_paths and f.difference_over_ga_seeds(result, "map", a, b, path, s).verdict == "A"
    ]
    return ", ".join(held) if held else "nowhere"


def _ee(result: StudyResult, key: str, path: str, field: str) -> np.ndarray:
    [entry] = select(result.evaluations, what="end_effector", variant=key, path=path, noise_std=result.operating_noise)
    return np.array([math.nan if v is None else v for v in entry[field]], dtype=float)  # NaN: diverged


def _ratio(result: StudyResult, part: str, noise: float) -> str:
    pid = f.summary(result, part, "pid", "spiral", noise)
    mb = f.summary(result, part, "model_based", "spiral", noise)
    ratio = f"{pid[0] / mb[0]:.2g}"
    return ratio + (f" (PID diverged {pid[2]}/{pid[3]})" if pid[2] else "")


def claims_table(result: StudyResult) -> Table:
    noise = result.operating_noise
    rows = []
    for path, a, b, claim, paper in PAIR_CLAIMS:
        d = f.difference_over_ga_seeds(result, "operating", a, b, path, noise)
        here = (
            f"{f.summary_text(result, 'operating', a, path, noise)} vs "
            f"{f.summary_text(result, 'operating', b, path, noise)}; A − B {d.text()}"
        )
        rows.append((claim, paper, here, _VERDICT[d.verdict], _where(result, path, a, b)))
    pid = f.summary(result, "operating", "pid", "spiral", noise)
    mb = f.summary(result, "operating", "model_based", "spiral", noise)
    ratio = pid[0] / mb[0]
    rows.append(
        (
            "PID's e_MS is 8 to 14 times model-based's on the spiral",
            "55 / 7 ≈ 8, 55 / 4 ≈ 14",
            _ratio(result, "operating", noise),
            "holds" if 8.0 <= ratio <= 14.0 and not pid[2] else "does not hold",
            "ratios at σ = "
            + ", ".join(f"{s:g}" for s in result.study.map_noise)
            + ": "
            + ", ".join(_ratio(result, "map", s) for s in result.study.map_noise),
        )
    )
    # Fig. 11: end-effector position error on the random path, shipped gains, paired over evaluation seeds
    others = ("pid", "fic", "observer_pd")
    rms = {k: _ee(result, k, "random", "ee_rms") for k in (*others, "model_based")}
    third = [paired_difference(rms["model_based"], (2.0 / 3.0) * rms[k]) for k in others]
    shares = []
    for k in others:
        mean, diverged = finite_mean(rms[k])
        shares.append(
            f"{f.short(k)} diverged" if diverged else f"{f.short(k)} {finite_mean(rms['model_based'])[0] / mean:.2f}"
        )
    rows.append(
        (
            "model-based lowers the end-effector error by more than a third against the others (random path)",
            "Fig. 11",
            "MB / other RMS error: " + ", ".join(shares),
            _joint({_VERDICT[d.verdict] for d in third}),
            "",
        )
    )
    worst = [paired_difference(rms[k], rms["pid"]) for k in ("fic", "observer_pd", "model_based")]
    rows.append(
        (
            "PID is the worst on the random path",
            "Fig. 11",
            "other − PID [m]: "
            + "; ".join(
                f"{f.short(k)} {d.text()}" for k, d in zip(("fic", "observer_pd", "model_based"), worst, strict=True)
            ),
            _joint({_VERDICT[d.verdict] for d in worst}),
            "",
        )
    )
    late = {k: _ee(result, k, "random", "ee_rms_late") for k in ("pid", "fic", "observer_pd")}
    overtakes = [paired_difference(late["fic"], late[k]) for k in ("pid", "observer_pd")]
    rows.append(
        (
            "the FIC overtakes PID and observer-PD in the long run (random path, last third)",
            "Fig. 11",
            "FIC − other [m]: "
            + "; ".join(f"{f.short(k)} {d.text()}" for k, d in zip(("pid", "observer_pd"), overtakes, strict=True)),
            _joint({_VERDICT[d.verdict] for d in overtakes}),
            "",
        )
    )
    return Table(
        "claims",
        f"The paper's claims on this plant, at the operating point (σ = {noise:g} rad) and over the ranking map",
        ("claim", "paper [deg²]", "here at the operating point [deg²]", "verdict", "holds in the map at σ [rad]"),
        rows,
        note="A − B: the paired difference of the tuned e_MS over GA seeds, mean [95 % interval] over the "
        "pairs where both stayed stable, with the pairs in which one diverged; holds / contradicted: the "
        "interval excludes zero in / against the claimed direction, or only the other one diverged; "
        "unresolved: neither.",
    )


def end_effector_table(result: StudyResult) -> Table:
    """The end-effector position errors of the shipped gains at the operating point, behind the Fig. 11 claims."""
    noise = result.operating_noise
    rows = []
    for path in result.study.paths:
        for key in (v.key for v in VARIANTS):
            [entry] = select(result.evaluations, what="end_effector", variant=key, path=path, noise_std=noise)
            cells = []
            for field in ("ee_rms", "ee_rms_late"):
                values = np.array([math.nan if v is None else v for v in entry[field]], dtype=float)
                stable = 1e3 * values[np.isfinite(values)]
                cells += [
                    float(stable.mean()) if stable.size else math.nan,
                    float(stable.std()) if stable.size else math.nan,
                ]
            diverged = int(
                np.count_nonzero(~np.isfinite(np.array([math.nan if v is None else v for v in entry["ee_rms"]])))
            )
            rows.append((path, f.label(key), *cells, f"{diverged}/{len(entry['ee_rms'])}" if diverged else ""))
    return Table(
        "end_effector",
        f"End-effector position error at the operating point (σ = {noise:g} rad), shipped gains, RMS [mm]",
        ("path", "controller", "whole path mean", "whole path std", "last third mean", "last third std", "diverged"),
        rows,
        note="mean ± std over the evaluation seeds where the run stayed stable; the paper's Fig. 11 claims "
        "are tested in the claims table.",
    )
