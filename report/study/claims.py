"""The paper's claims, each tested on this plant: at the operating point, and where in the ranking
map it holds (`claims_table`).

A claim about two controllers holds where their comparison over GA seeds (the tuning outcome,
Welch's interval, unpaired) favours the claimed one, by its p-value Holm-adjusted within the claims
family (`report.study.families`): on the stable runs, or by divergence where Fisher's test says the
shares differ (`report.study.stats`); it is contradicted where the same favours the other one, and
is unresolved otherwise. The end-effector claims (Fig. 11) are paired over the evaluation seeds of
the shipped gains.
"""

from __future__ import annotations

import math

import numpy as np

from . import findings as f
from .families import FRICTION_PAIRS, PAIR_CLAIMS, anchor, comparison, ee_runs, family
from .output import Table
from .plan import FOUR, VARIANTS
from .records import select
from .run import StudyResult
from .stats import finite_mean, sample_std

__all__ = ["claims_table", "end_effector_table", "PAIR_CLAIMS", "claim_verdicts"]

_VERDICT = {"A": "holds", "B": "contradicted", "tie": "unresolved"}


def _verdict(c) -> str:
    """A claim's verdict with the GA seeds it rests on: "holds (5 vs 5 GA seeds, Holm p = 0.003)"."""
    p = f"Holm p = {c.adjusted:.2g}" if math.isfinite(c.adjusted) else "no test"
    return f"{_VERDICT[c.verdict]} ({c.ga_seeds[0]} vs {c.ga_seeds[1]} GA seeds, {p})"


def claim_verdicts(result: StudyResult) -> dict:
    """The claims family's comparisons (`report.study.families`), adjusted."""
    return family(result, "claims")


def _joint(comparisons) -> str:
    """All of a claim's comparisons hold: it holds; any contradicted: it is; else unresolved. With the
    GA seeds it rests on and the adjusted p-values of the parts that decide it: at most the largest of
    those that hold (holds) or of those that contradict it (contradicted); unresolved: at least the
    smallest of those left undecided."""
    verdicts = {_VERDICT[c.verdict] for c in comparisons}
    if verdicts == {"holds"}:
        joint = "holds"
    else:
        joint = "contradicted" if "contradicted" in verdicts else "unresolved"
    if joint == "unresolved":
        undecided = min(c.adjusted for c in comparisons if c.verdict == "tie")
        p = f"Holm p ≥ {undecided:.2g}" if math.isfinite(undecided) else "not all tested"
    else:
        worst = max(c.adjusted for c in comparisons if _VERDICT[c.verdict] == joint)
        p = f"Holm p ≤ {worst:.2g}" if math.isfinite(worst) else "not all tested"
    seeds = comparisons[0].ga_seeds
    return f"{joint} ({seeds[0]} vs {seeds[1]} GA seeds, {p})"


def held_in_map(result: StudyResult, path: str, a: str, b: str) -> list[float]:
    """The map's σ at which "A beats B" on `path` over GA seeds, by the map family's adjusted verdicts."""
    if path not in result.study.map_paths:
        return []
    return [
        s for s in result.study.map_noise if comparison(result, "map", ("tuned", "map", s, path, a, b)).verdict == "A"
    ]


def _where(result: StudyResult, path: str, a: str, b: str) -> str:
    held = held_in_map(result, path, a, b)
    return ", ".join(f"{s:g}" for s in held) if held else "nowhere"


def _ee_claim(result: StudyResult, field: str, a: str, b: str, factor: float = 1.0, *where):
    return comparison(result, "claims", ("ee", field, a, b, factor, *where))


def _at_anchor(result: StudyResult) -> list[str]:
    """Plan 2: each claim's verdict at the plausible anchor σ (the map's spiral and square, the random
    path tuned whole), in the rows' order."""
    sigma = anchor(result)
    out = [_verdict(comparison(result, "claims", ("tuned", "map", sigma, p, a, b))) for p, a, b, *_ in PAIR_CLAIMS]
    pid, mb = (f.summary(result, "map", k, "spiral", sigma) for k in ("pid", "model_based"))
    out.append(f"{_ratio(result, 'map', sigma)}: " + ("holds" if 8.0 <= pid[0] / mb[0] <= 14.0 else "does not hold"))
    where = ("random", sigma)
    others = tuple(k for k in FOUR if k != "model_based")
    out.append(_joint([_ee_claim(result, "ee_rms", "model_based", k, 2.0 / 3.0, *where) for k in others]))
    out.append(_joint([_ee_claim(result, "ee_rms", k, "pid", 1.0, *where) for k in FOUR if k != "pid"]))
    out.append(_joint([_ee_claim(result, "ee_rms_late", "fic", k, 1.0, *where) for k in ("pid", "observer_pd")]))
    return out


def _paper_fic_row(result: StudyResult) -> tuple:
    """Plan 2: the FIC against PID decided on the paper's form, the incremental FIC, with friction."""
    a, b = FRICTION_PAIRS[0]
    cells = []
    for s in result.study.friction_noise:
        d = comparison(result, "claims", ("tuned", "friction", s, "spiral", a, b))
        here = " vs ".join(f.summary_text(result, "friction", k, "spiral", s) for k in (a, b))
        cells.append((s, here, d))
    return (
        "the FIC beats PID on the spiral, the paper's FIC (incremental), both with b = 100 N·m·s/rad",
        "20 vs 55",
        "; ".join(f"σ = {s:g}: {here}, A − B {d.text()}" for s, here, d in cells),
        "; ".join(f"σ = {s:g}: {_verdict(d)}" for s, _, d in cells),
        "",
        "",
    )


def _ratio(result: StudyResult, part: str, noise: float) -> str:
    pid = f.summary(result, part, "pid", "spiral", noise)
    mb = f.summary(result, part, "model_based", "spiral", noise)
    ratio = f"{pid[0] / mb[0]:.2g}"
    return ratio + (f" (PID diverged {pid[2]}/{pid[3]})" if pid[2] else "")


def claims_table(result: StudyResult) -> Table:
    noise = result.operating_noise
    rows = []
    for path, a, b, claim, paper in PAIR_CLAIMS:
        d = comparison(result, "claims", ("tuned", "operating", noise, path, a, b))
        here = (
            f"{f.summary_text(result, 'operating', a, path, noise)} vs "
            f"{f.summary_text(result, 'operating', b, path, noise)}; A − B {d.text()}"
        )
        rows.append((claim, paper, here, _verdict(d), _where(result, path, a, b)))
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
    others = tuple(k for k in FOUR if k != "model_based")
    rms = {k: ee_runs(result, k, "random", "ee_rms") for k in (*others, "model_based")}
    third = [_ee_claim(result, "ee_rms", "model_based", k, 2.0 / 3.0) for k in others]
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
            _joint(third),
            "",
        )
    )
    rivals = tuple(k for k in FOUR if k != "pid")
    worst = [_ee_claim(result, "ee_rms", k, "pid") for k in rivals]
    rows.append(
        (
            "PID is the worst on the random path",
            "Fig. 11",
            "other − PID [m]: " + "; ".join(f"{f.short(k)} {d.text()}" for k, d in zip(rivals, worst, strict=True)),
            _joint(worst),
            "",
        )
    )
    overtakes = [_ee_claim(result, "ee_rms_late", "fic", k) for k in ("pid", "observer_pd")]
    rows.append(
        (
            "the FIC overtakes PID and observer-PD in the long run (random path, last third)",
            "Fig. 11",
            "FIC − other [m]: "
            + "; ".join(f"{f.short(k)} {d.text()}" for k, d in zip(("pid", "observer_pd"), overtakes, strict=True)),
            _joint(overtakes),
            "",
        )
    )
    headers = ("claim", "paper [deg²]", "here at the operating point [deg²]", "verdict", "holds in the map at σ [rad]")
    if result.study.plan >= 2:
        rows = [(*row, cell) for row, cell in zip(rows, _at_anchor(result), strict=True)] + [_paper_fic_row(result)]
        headers += (f"verdict at σ = {anchor(result):g} (plausible)",)
    return Table(
        "claims",
        f"The paper's claims on this plant, at the operating point (σ = {noise:g} rad) and over the ranking map",
        headers,
        rows,
        note="A − B: the difference of the tuned e_MS over GA seeds, mean [Welch's raw 95 % interval] of the "
        "GA seeds' means over their stable runs, unpaired, with how many GA seeds each side has and the runs "
        "that diverged; the end-effector rows are paired over the evaluation seeds of the shipped gains. "
        "holds / contradicted: the p-value, Holm-adjusted within the claims family (the table's "
        f"{len(claim_verdicts(result))} tests), is below 0.05 in / against the claimed direction, by divergence "
        "where Fisher's exact test says the shares of diverged runs differ, else on the stable runs; "
        "unresolved: neither. Holds in the map: the σ at which the same comparison holds, Holm-adjusted "
        "within the ranking map's family.",
    )


def end_effector_table(result: StudyResult) -> Table:
    """The end-effector position errors of the shipped gains at the operating point, behind the Fig. 11 claims."""
    noise = result.operating_noise
    rows = []
    for path in result.study.paths:
        for key in (v.key for v in VARIANTS):
            [entry] = select(
                result.evaluations, what="end_effector", part="operating", variant=key, path=path, noise_std=noise
            )
            cells = []
            for field in ("ee_rms", "ee_rms_late"):
                values = np.array([math.nan if v is None else v for v in getattr(entry, field)], dtype=float)
                stable = 1e3 * values[np.isfinite(values)]
                cells += [
                    float(stable.mean()) if stable.size else math.nan,
                    sample_std(stable),
                ]
            diverged = sum(v is None or not math.isfinite(v) for v in entry.ee_rms)
            rows.append((path, f.label(key), *cells, f"{diverged}/{len(entry.ee_rms)}" if diverged else ""))
    return Table(
        "end_effector",
        f"End-effector position error at the operating point (σ = {noise:g} rad), shipped gains, RMS [mm]",
        ("path", "controller", "whole path mean", "whole path std", "last third mean", "last third std", "diverged"),
        rows,
        note="mean ± sample std over the evaluation seeds where the run stayed stable; the paper's Fig. 11 claims "
        "are tested in the claims table.",
    )
