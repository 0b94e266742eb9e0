"""The page's numbers from the later parts of the study: the feedforward at fixed gains, equal
effort, the realism settings, the end-effector errors (`more_facts`; the earlier parts: `facts`)."""

from __future__ import annotations

import numpy as np

from . import findings as f
from .conditions import shipped
from .families import ablation_cells, comparison
from .plan import FOUR, REALISM
from .records import select
from .robustness import order_text
from .run import StudyResult
from .stats import finite_mean
from .wording import g, tuned

__all__ = ["more_facts"]


def _fixed(result: StudyResult, what: str, path: str) -> float:
    """Model-based's shipped gains at the operating point on `path` under `what`: mean e_MS [deg²]."""
    sigma = result.operating_noise
    best = shipped(f.tuned_of(result, "operating", "model_based", path, sigma))
    entry = f.entry_of(result, "operating", "model_based", path, sigma, what=what)
    return finite_mean(f.noisy(result, entry, best))[0]


def _feedforward(result: StudyResult) -> dict[str, str]:
    cells = ablation_cells(result)
    full = sum(comparison(result, "feedforward", ("full", *c)).verdict == "A" for c in cells)
    gravity = sum(comparison(result, "feedforward", ("none", *c)).verdict == "B" for c in cells)
    return {
        "ff_cells": str(len(cells)),
        "ff_full_lower": str(full),
        "ff_gravity_lower": str(gravity),
        "ff_none_random": g(_fixed(result, "ablation:none", "random")),
        "ff_gravity_random": g(_fixed(result, "tuned", "random"), 2),
        "ff_gravity_sine": g(_fixed(result, "tuned", "sine")),
        "ff_full_sine": g(_fixed(result, "ablation:full", "sine"), 2),
    }


def _torque(result: StudyResult, part: str, key: str) -> float:
    sigma = result.operating_noise
    entry = f.entry_of(result, part, key, "spiral", sigma)
    best = shipped(f.tuned_of(result, part, key, "spiral", sigma))
    return float(np.mean(entry.noisy_torque(best)))


def _diverged(result: StudyResult, part: str, key: str, sigma: float) -> str:
    _, _, diverged, runs = f.summary(result, part, key, "spiral", sigma)
    return f"{diverged} of {runs}"


def _effort(result: StudyResult) -> dict[str, str]:
    sigma = result.operating_noise
    infeasible = [
        f.label(k)
        for k in FOUR
        if not all(job.result["feasible"] for job in f.tuned_of(result, "effort", k, "spiral", sigma).jobs)
    ]
    fixed = comparison(result, "operating", ("fixed", "effort", sigma, "spiral", "model_based", "observer_pd"))
    over = comparison(result, "operating", ("tuned", "effort", sigma, "spiral", "model_based", "observer_pd"))
    verdict = {"A": "model-based lower", "B": "observer-PD lower", "tie": "unresolved"}
    return {
        "effort_limit": g(result.effort_limit),
        "effort_infeasible": " and ".join(infeasible) or "none",
        "effort_meets": (
            f"{' and '.join(infeasible)} cannot meet it on the tuning seeds"
            if infeasible
            else "every controller meets it on the tuning seeds"
        ),
        "effort_pid_diverged": _diverged(result, "effort", "pid", sigma),
        "effort_fic_diverged": _diverged(result, "effort", "fic", sigma),
        "effort_opd": g(tuned(result, "effort", "observer_pd", "spiral", sigma), 2),
        "effort_mb": g(tuned(result, "effort", "model_based", "spiral", sigma), 2),
        "effort_fixed": f"{verdict[fixed.verdict]} (Holm p = {fixed.adjusted:.2g})",
        "effort_over": f"{verdict[over.verdict]}: {over.interval_text()}, Holm p = {over.adjusted:.2g}",
        "effort_over_seeds": str(over.ga_seeds[0]),
        "effort_full_torque": g(_torque(result, "operating", "model_based_full")),
    }


def _sensitivity_runs(result: StudyResult, what: str, key: str, level: dict) -> list:
    [entry] = select(result.evaluations, what=what, variant=key, changes=level)
    return [v for i in range(len(entry.e_ms)) for v in entry.noisy(i)]


def _count(runs: list) -> str:
    return f"{sum(v is None for v in runs)}"


def _sensitivity(result: StudyResult) -> dict[str, str]:
    sigma = result.operating_noise
    four = FOUR
    out: dict[str, str] = {}
    for name, levels in REALISM.items():
        for i, level in enumerate(levels):
            for key in four:
                runs = _sensitivity_runs(result, f"sensitivity:{name}", key, level)
                out[f"{name}{i}_{key}"] = g(finite_mean(runs)[0], 2)
                out[f"{name}{i}_{key}_diverged"] = _count(runs)
    out["sens_runs"] = str(len(_sensitivity_runs(result, "sensitivity:delay", "pid", REALISM["delay"][0])))
    nominal = {k: tuned(result, "operating", k, "spiral", sigma) for k in four}
    out.update({f"nominal_{k}": g(v, 2) for k, v in nominal.items()})
    # who is ahead where, as the table ranks them: by share of diverged runs, then by the stable runs' mean
    ahead = flips = rows = 0
    for name, levels in REALISM.items():
        for level in levels:
            runs = {k: _sensitivity_runs(result, f"sensitivity:{name}", k, level) for k in four}
            order = sorted(four, key=lambda k: (sum(v is None for v in runs[k]), finite_mean(runs[k])[0]))
            rows += 1
            ahead += order[:2] == ["model_based", "observer_pd"]
            flips += order.index("pid") < order.index("fic")
    out.update(sens_rows=str(rows), sens_mb_opd_ahead=str(ahead), sens_pid_ahead_of_fic=str(flips))
    retuned = {k: f.summary(result, "sensitivity", k, "spiral", sigma) for k in four}
    out["retuned_all_stable"] = "stable in every run" if all(v[2] == 0 for v in retuned.values()) else "not all stable"
    out.update({f"retuned_{k}": g(v[0], 2) for k, v in retuned.items()})
    order = f.ranking(result, "sensitivity", "spiral", sigma)
    out["retuned_order"] = order_text(order)
    out["retuned_paper"] = {"holds": "the paper's", "partly": "the paper's in part", "no": "not the paper's"}[
        f.paper_order(order)
    ]
    out["gap_before"] = g(nominal["pid"] / nominal["model_based"], 2)
    out["gap_after"] = g(retuned["pid"][0] / retuned["model_based"][0], 2)
    return out


def _end_effector(result: StudyResult) -> dict[str, str]:
    sigma = result.operating_noise
    rms = {}
    for key in ("observer_pd", "model_based"):
        [entry] = select(
            result.evaluations, what="end_effector", part="operating", variant=key, path="random", noise_std=sigma
        )
        rms[key] = 1e3 * finite_mean(entry.ee_rms)[0]
    ratios = [
        tuned(result, "map", "pid", "spiral", s) / tuned(result, "map", "model_based", "spiral", s)
        for s in result.study.map_noise
    ]
    op_ratio = tuned(result, "operating", "pid", "spiral", sigma) / tuned(
        result, "operating", "model_based", "spiral", sigma
    )
    return {
        "ee_mb_random": g(rms["model_based"], 2),
        "ee_opd_random": g(rms["observer_pd"], 2),
        "ratio_max_map": g(max(ratios), 2),
        "ratio_op": g(op_ratio, 2),
    }


def more_facts(result: StudyResult) -> dict[str, str]:
    """The later parts' numbers, by name."""
    out: dict[str, str] = {}
    for part in (_feedforward(result), _effort(result), _sensitivity(result), _end_effector(result)):
        out.update(part)
    return out
