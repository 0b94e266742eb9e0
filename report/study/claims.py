"""The paper's claims, each tested on this plant: at the operating point, and where in the ranking
map it holds (`claims_table`).

A claim about two controllers holds where the 95 % interval of their paired difference over GA
seeds (the tuning outcome) excludes zero in the claimed direction, is contradicted where it
excludes zero the other way, and is unresolved otherwise. The end-effector claims (Fig. 11) are
paired over the evaluation seeds of the shipped gains.
"""

from __future__ import annotations

import math

import numpy as np

from ..tables import Table
from . import findings as f
from .run import StudyResult, select
from .stats import Difference, paired_difference

__all__ = ["claims_table", "PAIR_CLAIMS"]

PAIR_CLAIMS = (
    ("spiral", "model_based", "observer_pd", "model-based beats observer-PD on the spiral", "7 (or 4) vs 12"),
    ("spiral", "observer_pd", "fic", "observer-PD beats the FIC on the spiral", "12 vs 20"),
    ("spiral", "fic", "pid", "the FIC beats PID on the spiral", "20 vs 55"),
    ("square", "observer_pd", "pid", "observer-PD beats PID on the square", "52 vs 78"),
    ("square", "model_based", "observer_pd", "model-based beats observer-PD on the square", "best on both paths"),
)
"""(path, A, B, the claim "A beats B", the paper's figures [deg²])."""


def _verdict(d: Difference) -> str:
    return {"A": "holds", "B": "contradicted", "tie": "unresolved"}[d.verdict]


def _where(result: StudyResult, path: str, a: str, b: str) -> str:
    held = [
        f"{s:g}"
        for s in result.study.map_noise
        if path in result.study.map_paths and f.difference_over_ga_seeds(result, "map", a, b, path, s).verdict == "A"
    ]
    return ", ".join(held) if held else "nowhere"


def _ee(result: StudyResult, key: str, path: str, field: str) -> list[float]:
    [entry] = select(result.evaluations, what="end_effector", variant=key, path=path, noise_std=result.operating_noise)
    return entry[field]


def claims_table(result: StudyResult) -> Table:
    noise = result.operating_noise
    rows = []
    for path, a, b, claim, paper in PAIR_CLAIMS:
        d = f.difference_over_ga_seeds(result, "operating", a, b, path, noise)
        here = (
            f"{f.condition_e_ms(result, 'operating', a, path, noise):.3g} vs "
            f"{f.condition_e_ms(result, 'operating', b, path, noise):.3g}; A − B {d.text()}"
        )
        rows.append((claim, paper, here, _verdict(d), _where(result, path, a, b)))
    pid = f.condition_e_ms(result, "operating", "pid", "spiral", noise)
    mb = f.condition_e_ms(result, "operating", "model_based", "spiral", noise)
    ratio = pid / mb if math.isfinite(pid) and math.isfinite(mb) and mb > 0 else math.inf
    ratios = []
    for s in result.study.map_noise:
        map_pid = f.condition_e_ms(result, "map", "pid", "spiral", s)
        ratios.append(f"{map_pid / f.condition_e_ms(result, 'map', 'model_based', 'spiral', s):.2g}")
    rows.append(
        (
            "PID's e_MS is 8 to 14 times model-based's on the spiral",
            "55 / 7 ≈ 8, 55 / 4 ≈ 14",
            f"{ratio:.3g}",
            "holds" if 8.0 <= ratio <= 14.0 else "does not hold",
            "ratios at σ = " + ", ".join(f"{s:g}" for s in result.study.map_noise) + ": " + ", ".join(ratios),
        )
    )
    # Fig. 11: end-effector position error on the random path, shipped gains, paired over evaluation seeds
    others = [k for k in ("pid", "fic", "observer_pd")]
    mb_rms = np.array(_ee(result, "model_based", "random", "ee_rms"))
    worst_margin = max(
        (paired_difference(mb_rms, (2.0 / 3.0) * np.array(_ee(result, k, "random", "ee_rms"))) for k in others),
        key=lambda d: d.mean,
    )
    shares = ", ".join(
        f"{f.short(k)} {float(np.mean(mb_rms) / np.mean(_ee(result, k, 'random', 'ee_rms'))):.2f}" for k in others
    )
    rows.append(
        (
            "model-based lowers the end-effector error by more than a third against the others (random path)",
            "Fig. 11",
            f"MB / other RMS error: {shares}; worst MB − ⅔·other {worst_margin.text()} m",
            _verdict(worst_margin),
            "",
        )
    )
    rms = {k: np.array(_ee(result, k, "random", "ee_rms")) for k in ("pid", "fic", "observer_pd", "model_based")}
    pid_worst = [paired_difference(rms[k], rms["pid"]) for k in ("fic", "observer_pd", "model_based")]
    verdicts = {_verdict(d) for d in pid_worst}
    rows.append(
        (
            "PID is the worst on the random path",
            "Fig. 11",
            "others − PID: "
            + "; ".join(
                f"{f.short(k)} {d.text()} m"
                for k, d in zip(("fic", "observer_pd", "model_based"), pid_worst, strict=True)
            ),
            "holds" if verdicts == {"holds"} else ("contradicted" if "contradicted" in verdicts else "unresolved"),
            "",
        )
    )
    late = {k: np.array(_ee(result, k, "random", "ee_rms_late")) for k in ("pid", "fic", "observer_pd")}
    fic_late = [paired_difference(late["fic"], late[k]) for k in ("pid", "observer_pd")]
    verdicts = {_verdict(d) for d in fic_late}
    rows.append(
        (
            "the FIC overtakes PID and observer-PD in the long run (random path, last third)",
            "Fig. 11",
            "FIC − other: "
            + "; ".join(f"{f.short(k)} {d.text()} m" for k, d in zip(("pid", "observer_pd"), fic_late, strict=True)),
            "holds" if verdicts == {"holds"} else ("contradicted" if "contradicted" in verdicts else "unresolved"),
            "",
        )
    )
    return Table(
        "claims",
        f"The paper's claims on this plant, at the operating point (σ = {noise:g} rad) and over the ranking map",
        ("claim", "paper [deg²]", "here at the operating point [deg²]", "verdict", "holds in the map at σ [rad]"),
        rows,
        note="A − B: the paired difference of the tuned e_MS over GA seeds, mean [95 % interval]; holds / "
        "contradicted: the interval excludes zero in / against the claimed direction; unresolved: it does not.",
    )
