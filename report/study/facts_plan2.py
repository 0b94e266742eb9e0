"""The numbers plan 2's page says beyond plan 1's (`plan2_facts`): the search with its rule and
the plausibility bound, the paper's magnitudes and ratios within and beyond it, the square's
cross-check, the paper's FIC with friction and its linear closed loop, the positional FIC's linear
region, the random path tuned whole, computed torque and the margins."""

from __future__ import annotations

import math

from . import findings as f
from .claims import claims_table
from .families import FRICTION_PAIRS, anchor, comparison
from .parts import INCREMENTAL_FIC
from .plan import FRICTIONLESS_FIC, PAPER_E_MS
from .records import select
from .run import StudyResult
from .stats import finite_mean
from .tables_plan2 import PAPER_SQUARE, RATIOS, confirming_runs, ratio_rows, reach
from .wording import g, sigma_list, tuned

__all__ = ["plan2_facts", "ENCODER_BITS"]

ENCODER_BITS = 10
"""The coarser encoder of the realism settings (`report.study.plan.REALISM`), whose quantisation noise
the plausibility bound is set against."""


def _where(result: StudyResult, at: float | None) -> str:
    if at is None:
        return "nowhere in the search"
    side = "within the bound" if at <= result.study.plausible_noise else "only beyond the bound"
    return f"{side}, at σ = {sigma_list([at])} rad"


def _rule_unmet(result: StudyResult) -> str:
    """Where the picked σ's own GA seeds still diverged (the fallbacks spent), a sentence saying so; else ""."""
    point = next(p for p in result.search if p["noise_std"] == result.operating_noise)
    lost = {k: n for k, n in (point.get("confirm_diverged") or {}).items() if n}
    if not lost:
        return ""
    runs = confirming_runs(result, point)
    who = ", ".join(f"{result.study.variant(k).title} {n}" for k, n in lost.items())
    return (
        f" Its own rule is not met there: after {result.study.fallbacks} fallbacks the search stopped at it"
        f" with {sum(lost.values())} of its {runs} confirming runs diverged ({who}), so the operating"
        " point is where the search stopped, not a σ its rule accepts."
    )


def _search(result: StudyResult) -> dict[str, str]:
    study, sigma = result.study, result.operating_noise
    at = next(p for p in result.search if p["noise_std"] == sigma)["e_ms"]
    rejected = [p["noise_std"] for p in result.search if p.get("rejected")]
    lost = [p["noise_std"] for p in result.search if sum(p.get("diverged", {}).values())]
    unmet = _rule_unmet(result)
    out = {
        "sigma": f"{sigma:g}",
        "sigma_deg": f"{math.degrees(sigma):.2g}",
        "op_plausible": "within" if sigma <= study.plausible_noise else "beyond",
        "plausible": sigma_list([study.plausible_noise]),
        "plausible_deg": f"{math.degrees(study.plausible_noise):.2g}",
        "encoder_bits": f"{ENCODER_BITS}",
        "quantisation_10bit": f"{2 * math.pi / 2**ENCODER_BITS / math.sqrt(12):.1e}",
        "anchor": sigma_list([anchor(result)]),
        "search_seeds": f"{min(study.search_seeds)} to {max(study.search_seeds)}",
        "search_seed_count": str(len(study.search_seeds)),
        "search_grid": sigma_list(sorted(study.search_noise)),
        "focus_noise": sigma_list(study.focus_noise),
        "search_rejected": ("σ = " + sigma_list(rejected)) if rejected else "no σ",
        "search_gap": f"{result.study.search_gap:g}",
        "search_lost": ("σ = " + sigma_list(lost)) if lost else "no σ",
        "search_unmet": unmet,
        "op_rule_note": "; its divergence rule is not met there, section 2" if unmet else "",
        "search_pid": g(at["pid"]),
        "search_fic": g(at["fic"]),
        "search_opd": g(at["observer_pd"]),
        "search_mb": g(at["model_based"]),
        "paper_pid": f"{PAPER_E_MS['pid'][0]:g}",
        "paper_fic": f"{PAPER_E_MS['fic'][0]:g}",
        "paper_opd": f"{PAPER_E_MS['observer_pd'][0]:g}",
        "paper_mb": " or ".join(f"{v:g}" for v in PAPER_E_MS["model_based"]),
        "pid_reaches": _where(result, reach(result, "pid", PAPER_E_MS["pid"][0])),
        "fic_reaches": _where(result, reach(result, "fic", PAPER_E_MS["fic"][0])),
        "opd_reaches": _where(result, reach(result, "observer_pd", PAPER_E_MS["observer_pd"][0])),
        "mb_reaches": _where(result, reach(result, "model_based", min(PAPER_E_MS["model_based"]))),
    }
    for (a, b, within, beyond), (ka, kb) in zip(ratio_rows(result), RATIOS, strict=True):
        name = f"{f.short(ka).lower()}_{f.short(kb).lower()}"
        out[f"{name}_within"], out[f"{name}_beyond"] = g(within, 2), g(beyond, 2)
        out[f"{name}_paper"] = (
            f"{min(PAPER_E_MS[a]) / max(PAPER_E_MS[b]):.2g}–{max(PAPER_E_MS[a]) / min(PAPER_E_MS[b]):.2g}"
        )
    return out


def _square(result: StudyResult) -> dict[str, str]:
    sigma = anchor(result)
    cells = {}
    for path in ("spiral", "square"):
        [entry] = select(result.evaluations, what="paper", variant="pid", path=path, noise_std=sigma)
        cells[path] = finite_mean(entry.e_ms[0])[0]
    return {
        "square_pid": g(cells["square"]),
        "square_spiral_pid": g(cells["spiral"]),
        "square_ratio": g(cells["square"] / cells["spiral"], 2),
        "paper_square_pid": f"{PAPER_SQUARE['pid']:g}",
        "paper_square_ratio": g(PAPER_SQUARE["pid"] / PAPER_E_MS["pid"][0], 3),
    }


def _friction(result: StudyResult) -> dict[str, str]:
    study = result.study
    a, b = FRICTION_PAIRS[0]
    verdicts, values = [], []
    for s in study.friction_noise:
        c = comparison(result, "claims", ("tuned", "friction", s, "spiral", a, b))
        who = {"A": "the FIC lower", "B": "PID lower", "tie": "unresolved"}[c.verdict]
        verdicts.append(
            f"at σ = {sigma_list([s])} rad {who} "
            f"(Holm p = {c.adjusted:.2g}, {c.ga_seeds[0]} vs {c.ga_seeds[1]} GA seeds)"
        )
        values.append(
            f"{g(tuned(result, 'friction', a, 'spiral', s))} against {g(tuned(result, 'friction', b, 'spiral', s))}"
        )
    lost, total, same_lost, same_total = 0, 0, 0, 0
    for s in study.friction_noise:
        _, _, k, n = f.summary(result, "friction", FRICTIONLESS_FIC, "spiral", s)
        lost, total = lost + k, total + n
        entry = f.entry_of(result, "friction", INCREMENTAL_FIC, "spiral", s, what="frictionless")
        runs = [v for i in range(len(entry.e_ms)) for v in entry.noisy(i)]
        same_lost, same_total = same_lost + sum(v is None for v in runs), same_total + len(runs)
    rows = result.extras["fic_structure"]
    paper = next(r for r in rows if r["gains"] == "paper")
    tuned_rows = [r for r in rows if r["gains"] != "paper"]
    return {
        "friction_b": "100",
        "friction_noise": sigma_list(study.friction_noise),
        "fic_pid_friction": "; ".join(verdicts),
        "fic_pid_friction_values": "; ".join(values),
        "fic_b0_diverged": f"{lost} of {total}",
        "fic_same_gains_diverged": f"{same_lost} of {same_total}",
        "rho_paper_b0": f"{paper['rho_frictionless']:.4f}",
        "rho_paper_b100": f"{paper['rho_friction']:.4f}",
        "rho_tuned_b0_min": f"{min(r['rho_frictionless'] for r in tuned_rows):.4f}",
        "rho_tuned_b100_min": f"{min(r['rho_friction'] for r in tuned_rows):.4f}",
        "fic_b0_note": _bounded_note(lost, min(r["rho_frictionless"] for r in tuned_rows)),
    }


def _bounded_note(lost: int, rho: float) -> str:
    """Where the frictionless FIC's runs stay bounded although its linear loop is unstable, a sentence
    saying what that means; else ""."""
    if lost or rho < 1.0:
        return ""
    return (
        " Its runs stay bounded although its linear loop is unstable: the linear loop describes the FIC"
        " only inside its linear region, so these runs cannot have stayed there, and for such gains the"
        " simulation, not the linear test, decides."
    )


def _linear(result: StudyResult) -> dict[str, str]:
    rows = result.extras["fic_linear"]
    share = {part: [r["outside_share"] for r in rows if r["part"] == part] for part in ("map", "operating")}
    return {
        "linear_map_share": f"{100 * min(share['map']):.0f}–{100 * max(share['map']):.0f} %",
        "linear_op_share": f"{100 * min(share['operating']):.0f}–{100 * max(share['operating']):.0f} %",
    }


def _random(result: StudyResult) -> dict[str, str]:
    out = {"random_noise": sigma_list(result.study.random_noise)}
    lost = []
    for s in result.study.random_noise:
        counts = [str(f.summary(result, "random", k, "random", s)[2]) for k in ("pid", "fic")]
        runs = f.summary(result, "random", "pid", "random", s)[3]
        lost.append(f"{' and '.join(counts)} of {runs} runs at σ = {sigma_list([s])} rad")
    out["random_diverged"] = "; ".join(lost)
    return out


def _computed_torque(result: StudyResult) -> dict[str, str]:
    study = result.study
    ratios = [
        tuned(result, "map", "computed_torque", p, s) / tuned(result, "map", "model_based", p, s)
        for s in study.map_noise
        for p in study.map_paths
    ]
    sigma = result.operating_noise
    op = [
        tuned(result, "operating", "computed_torque", p, sigma) / tuned(result, "operating", "model_based", p, sigma)
        for p in study.paths
    ]
    return {
        "ct_mb_map": f"{g(min(ratios), 2)} to {g(max(ratios), 2)}",
        "ct_mb_op": f"{g(min(op), 2)} to {g(max(op), 2)}",
    }


def _margins(result: StudyResult) -> dict[str, str]:
    rows = result.extras["margins"]
    stable = [r for r in rows if r["stable"]]
    alpha = [r["disk_margin"] for r in stable if r["disk_margin"] is not None]
    return {
        "margin_sets": str(len(rows)),
        "margin_unstable": str(len(rows) - len(stable)),
        "margin_alpha": f"{g(min(alpha), 2)} to {g(max(alpha), 2)}" if alpha else "none",
    }


def _claims(result: StudyResult) -> dict[str, str]:
    """How the claims came out at the plausible anchor (the claims table's last column)."""
    column = [str(row[-1]) for row in claims_table(result).rows if row[-1]]
    holds = [c for c in column if c.startswith("holds") or c.endswith(": holds")]
    contradicted = [c for c in column if c.startswith("contradicted")]
    return {
        "anchor_holds": str(len(holds)),
        "anchor_contradicted": str(len(contradicted)),
        "anchor_claims": str(len(column)),
    }


def plan2_facts(result: StudyResult) -> dict[str, str]:
    """Plan 2's numbers by name, its search's among them (in place of plan 1's)."""
    out: dict[str, str] = {}
    for part in (_search, _square, _friction, _linear, _random, _computed_torque, _margins, _claims):
        out.update(part(result))
    return out
