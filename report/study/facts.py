"""The numbers docs/results.md says in its prose, each computed from the study's record (`facts`):
counts, e_MS, ratios, divergence times and shares, and the verdicts they rest on. The page's
template names them (`report.study.page`); docs/model.md's sentence on σ reads the same ones.
"""

from __future__ import annotations

import math

import numpy as np

from sim.names import PATH_KINDS
from sim.scenario import Scenario

from . import findings as f
from .conditions import shipped
from .evaluate import REPRODUCES_TO
from .facts_more import more_facts
from .facts_plan2 import plan2_facts
from .families import comparison, family
from .paper import TABLE_4
from .plan import PAPER_E_MS, PAPER_GA
from .records import Evaluation, select
from .run import StudyResult
from .stats import ALPHA
from .wording import g, sigma_list, tuned, words

__all__ = ["facts", "PAGE_NOISE", "covers"]

PAGE_NOISE = (0.0, 1e-3, 3e-3, 1e-2)
"""[rad] the σ at which the page quotes the paper's PID gains; 1e-2 also a σ of the ranking map."""


def covers(result: StudyResult) -> bool:
    """Whether the study holds every condition the page's prose names (a reduced study does not)."""
    study = result.study
    return (
        set(PAGE_NOISE) <= set(study.paper_noise)
        and 1e-2 in study.map_noise
        and len(study.map_noise) >= 2
        and {"spiral", "square", "sine", "random"} <= set(study.paths)
        and set(study.map_paths) == {"spiral", "square"}
        and (study.plan < 2 or (bool(study.friction_noise) and 1e-2 in study.random_noise))
    )


def _diverged(result: StudyResult, part: str, key: str, path: str, noise: float) -> str:
    _, _, diverged, runs = f.summary(result, part, key, path, noise)
    return f"{diverged} of {runs}"


def _paper(result: StudyResult, key: str, path: str, noise: float) -> Evaluation:
    [entry] = select(result.evaluations, what="paper", variant=key, path=path, noise_std=noise)
    return entry


def _verdict(result: StudyResult, fam: str, key: tuple) -> str:
    return comparison(result, fam, key).verdict


def _header(result: StudyResult, record: dict) -> dict[str, str]:
    runs = sum(sum(map(len, e.e_ms)) if isinstance(e, Evaluation) else len(e.seeds) for e in result.evaluations)
    some = record["jobs"][0]["spec"]
    random_tuned = result.study.tuned_duration("random") or PATH_KINDS["random"]["duration"]
    return {
        "command": record["command"],
        "wall_minutes": f"{record['wall_time_s'] / 60:.1f}",
        "wall_seconds": f"{record['wall_time_s']:,.0f}",
        "jobs": f"{len(record['jobs']):,}",
        "runs": f"{runs:,}",
        "population": str(result.study.population),
        "paper_generations": str(PAPER_GA["generations"]),
        "confidence": f"{100 * (1 - ALPHA):g}",
        "reproduces_to": f"{REPRODUCES_TO:.0e}".replace("e-0", "e-"),
        "rounding": record.get("rounding", "not recorded"),
        "generations": str(result.study.generations),
        "tuning_seeds": ", ".join(map(str, result.study.tuning_seeds)),
        "tuning_seed_count": str(len(result.study.tuning_seeds)),
        "own_tuning_seeds": _own_tuning_seeds(result.study),
        "validation_seeds": f"{min(some['validation']['noise_seeds'])} to {max(some['validation']['noise_seeds'])}",
        "validation_seed_count": str(len(some["validation"]["noise_seeds"])),
        "evaluation_seeds": f"{min(result.study.evaluation_seeds)} to {max(result.study.evaluation_seeds)}",
        "evaluation_seed_count": str(len(result.study.evaluation_seeds)),
        "ga_seeds": str(result.study.ga_seeds),
        "ga_seeds_operating": str(result.study.ga_seeds_operating),
        "widen_decades": f"{result.study.widen_decades:g}",
        "spiral_seconds": f"{PATH_KINDS['spiral']['duration']:g}",
        "spiral_radius_mm": f"{1e3 * PATH_KINDS['spiral']['radius']:g}",
        "sine_hz": f"{PATH_KINDS['sine']['frequency']:g}",
        "random_seconds": f"{PATH_KINDS['random']['duration']:g}",
        "random_tuned_seconds": f"{random_tuned:g}",
        "random_factor": f"{PATH_KINDS['random']['duration'] / random_tuned:g}",
    }


def _unresolved_clause(paths: list[str]) -> str:
    """ " (on the spiral not resolved after the adjustment)", or "" where every path is resolved."""
    return f" (on the {', '.join(paths)} not resolved after the adjustment)" if paths else ""


def _own_tuning_seeds(study) -> str:
    """The paths tuned on other noise seeds than the rest, and why, as a clause ("" if none)."""
    sample_time = Scenario().sample_time
    clauses = []
    for path, seeds in study.path_tuning_seeds:
        samples = PATH_KINDS[path]["duration"] / sample_time * len(seeds)
        spiral = PATH_KINDS["spiral"]["duration"] / sample_time * len(study.tuning_seeds)
        clauses.append(
            f"; the {path} path over {len(seeds)} ({', '.join(map(str, seeds))}), since its "
            f"{PATH_KINDS[path]['duration']:g} s hold {samples:,.0f} samples of noise, more than the spiral's "
            f"{len(study.tuning_seeds)} seeds of {PATH_KINDS['spiral']['duration']:g} s ({spiral:,.0f})"
        )
    return "".join(clauses)


def _paper_gains(result: StudyResult) -> dict[str, str]:
    pid = {s: _paper(result, "pid", "spiral", s) for s in PAGE_NOISE}
    e = {s: f.finite_mean(entry.e_ms[0]) for s, entry in pid.items()}
    times = [
        t
        for key in ("observer_pd", "model_based")
        for entry in select(result.evaluations, what="paper", variant=key)
        for t in entry.diverged_at[0]
    ]
    tuned_pid = tuned(result, "map", "pid", "spiral", 1e-2)
    lp = [v for v in TABLE_4["observer_pd"]["L_P"]]
    ld = [v for v in TABLE_4["observer_pd"]["L_D"]]
    return {
        "paper_pid_0": g(e[0.0][0], 2),
        "paper_pid_1e3": g(e[1e-3][0], 2),
        "paper_pid_3e3": g(e[3e-3][0], 2),
        "paper_pid_1e2": g(e[1e-2][0], 2),
        "page_sigma_low": sigma_list([PAGE_NOISE[1]]),
        "page_sigma_mid": sigma_list([PAGE_NOISE[2]]),
        "page_sigma_high": sigma_list([PAGE_NOISE[3]]),
        "paper_pid_1e2_diverged": f"{e[1e-2][1]} in {len(pid[1e-2].e_ms[0])}",
        "paper_pid_fold": g(e[1e-2][0] / tuned_pid, 2),
        # every run of the paper's observer gains diverged (None nowhere), and within this time
        "paper_observer_all_diverged": "every" if all(t is not None for t in times) else "not every",
        "paper_observer_within": g(max((t for t in times if t is not None), default=math.inf), 2),
        "paper_lp": f"{min(lp):g} to {max(lp):g}",
        "paper_ld": f"{min(ld):g} to {max(ld):g}",
    }


def _search(result: StudyResult) -> dict[str, str]:
    sigma = result.operating_noise
    at = next(p for p in result.search if p["noise_std"] == sigma)["e_ms"]
    rows = sorted(result.search, key=lambda p: p["noise_std"])

    def reaches(key: str, target: float) -> str:
        """Where the search's tuned e_MS of `key` crosses `target` (or does not)."""
        for low, high in zip(rows, rows[1:], strict=False):
            a, b = low["e_ms"][key], high["e_ms"][key]
            if math.isfinite(a) and a < target <= (b if math.isfinite(b) else math.inf):
                return (
                    f"between σ = {low['noise_std']:g} ({g(a)}) and {high['noise_std']:g} "
                    f"({'diverged' if not math.isfinite(b) else g(b)})"
                )
        return "nowhere in the search"

    first_diverged = next(p["noise_std"] for p in rows if not math.isfinite(p["e_ms"]["pid"]))
    entry = f.entry_of(result, "search", "pid", "spiral", first_diverged)
    pid_lost = sum(v is None for v in f.noisy(result, entry, 0))
    return {
        "sigma": f"{sigma:g}",
        "sigma_deg": f"{math.degrees(sigma):.1f}",
        "sigma_deg_round": f"{math.degrees(sigma):.0f}",
        "search_pid": g(at["pid"]),
        "search_fic": g(at["fic"]),
        "search_opd": g(at["observer_pd"]),
        "search_mb": g(at["model_based"]),
        "paper_pid": f"{PAPER_E_MS['pid'][0]:g}",
        "paper_fic": f"{PAPER_E_MS['fic'][0]:g}",
        "paper_opd": f"{PAPER_E_MS['observer_pd'][0]:g}",
        "paper_mb": " or ".join(f"{v:g}" for v in PAPER_E_MS["model_based"]),
        "paper_mb_low": f"{min(PAPER_E_MS['model_based']):g}",
        "opd_ratio": g(PAPER_E_MS["observer_pd"][0] / at["observer_pd"], 2),
        "mb_ratio": "–".join(g(v / at["model_based"], 2) for v in sorted(PAPER_E_MS["model_based"])),
        "pid_first_diverged": f"{first_diverged:g}",
        "pid_first_diverged_runs": f"{pid_lost} of {len(result.study.evaluation_seeds)}",
        "opd_reaches": reaches("observer_pd", PAPER_E_MS["observer_pd"][0]),
        "mb_reaches": reaches("model_based", min(PAPER_E_MS["model_based"])),
        "pid_reaches": reaches("pid", PAPER_E_MS["pid"][0]),
    }


def _map(result: StudyResult) -> dict[str, str]:
    study = result.study
    spiral_holds = [s for s in study.map_noise if f.paper_order(f.ranking(result, "map", "spiral", s)) == "holds"]
    cells = [(s, p) for s in study.map_noise for p in study.map_paths]
    mb_opd = {
        kind: sum(_verdict(result, "map", (kind, "map", s, p, "model_based", "observer_pd")) == "A" for s, p in cells)
        for kind in ("fixed", "tuned")
    }
    fic_pid = [
        s for s in study.map_noise if _verdict(result, "map", ("tuned", "map", s, "spiral", "fic", "pid")) == "A"
    ]
    low = min(study.map_noise)
    firsts = {p: f.ranking(result, "map", p, low) for p in study.map_paths}
    low_family = [c for k, c in family(result, "map").items() if k[2] == low]
    high = [s for s in study.map_noise if s >= 1e-2]
    spread = [
        abs(tuned(result, "map", "fic", "spiral", s) / tuned(result, "map", "pid", "spiral", s) - 1) for s in high
    ]
    widened = [
        t.boxes[-1]["K_P"][1]
        for c, t in result.tuned.items()
        if c.part == "map" and c.noise_std == low and t.boxes and "K_P" in t.boxes[-1]
    ]
    mid = sorted(study.map_noise)[1]
    return {
        "map_holds": sigma_list(spiral_holds),
        "map_cells": str(len(cells)),
        "mb_opd_fixed": str(mb_opd["fixed"]),
        "mb_opd_tuned": str(mb_opd["tuned"]),
        "fic_pid_spiral": "at σ = " + sigma_list(fic_pid) if fic_pid else "at no σ of the map",
        "low": sigma_list([low]),
        "mid": sigma_list([mid]),
        "high": sigma_list(high),
        "low_best": " and ".join(sorted({f.label(o[0]) for o in firsts.values()})),
        "low_worst": " and ".join(sorted({f.label(o[-1]) for o in firsts.values()})),
        "low_resolved": f"{sum(c.verdict != 'tie' for c in low_family)} of {len(low_family)}",
        "low_kp_max": f"{max(widened):g}" if widened else "its default",
        "mid_mb_pid_spiral": words(result, "map", mid, "spiral", "model_based", "pid"),
        "mid_mb_pid_square": words(result, "map", mid, "square", "model_based", "pid"),
        "fic_pid_spread": f"{100 * max(spread):.0f}",
    }


def _operating(result: StudyResult) -> dict[str, str]:
    sigma = result.operating_noise
    paths = result.study.paths
    beats: dict[str, list[str]] = {}
    for other in ("observer_pd", "pid"):
        beats[other] = [
            p
            for p in paths
            if _verdict(result, "operating", ("tuned", "operating", sigma, p, "model_based", other)) == "A"
        ]
    ratio = [
        tuned(result, "operating", "model_based", p, sigma) / tuned(result, "operating", "model_based_full", p, sigma)
        for p in paths
    ]
    torque = {}
    for key in ("model_based", "model_based_full"):
        for p in paths:
            entry = f.entry_of(result, "operating", key, p, sigma)
            best = shipped(f.tuned_of(result, "operating", key, p, sigma))
            torque[key, p] = float(np.mean(entry.noisy_torque(best)))
    lower = [p for p in paths if torque["model_based_full", p] < torque["model_based", p]]
    random_at = []
    for key in ("pid", "fic"):
        entry = f.entry_of(result, "operating", key, "random", sigma)
        at = entry.diverged_at[shipped(f.tuned_of(result, "operating", key, "random", sigma))][0]
        random_at.append(g(at, 2) if at is not None else "never")
    return {
        "mb_beats_opd": ", ".join(beats["observer_pd"]) or "no path",
        "mb_beats_pid": ", ".join(beats["pid"]) or "no path",
        "mb_not_beats_pid": ", ".join(p for p in paths if p not in beats["pid"]) or "no path",
        "mb_not_beats_pid_clause": _unresolved_clause([p for p in paths if p not in beats["pid"]]),
        "op_fic_pid_spiral": words(result, "operating", sigma, "spiral", "fic", "pid", part="operating"),
        "op_fic_pid_square": words(result, "operating", sigma, "square", "fic", "pid", part="operating"),
        "op_fic_square": g(tuned(result, "operating", "fic", "square", sigma)),
        "op_pid_square": g(tuned(result, "operating", "pid", "square", sigma)),
        "op_pid_spiral_diverged": _diverged(result, "operating", "pid", "spiral", sigma),
        "op_fic_spiral_diverged": _diverged(result, "operating", "fic", "spiral", sigma),
        "op_pid_sine_diverged": _diverged(result, "operating", "pid", "sine", sigma),
        "op_fic_sine_diverged": _diverged(result, "operating", "fic", "sine", sigma),
        "op_pid_random_diverged": _diverged(result, "operating", "pid", "random", sigma),
        "op_fic_random_diverged": _diverged(result, "operating", "fic", "random", sigma),
        "random_diverged_at": " and ".join(random_at),
        "random_shipped_clause": (
            "their shipped gains do not diverge"
            if set(random_at) == {"never"}
            else f"their shipped gains diverge at {' and '.join(random_at)} s"
        ),
        "full_fold": f"{min(ratio):.0f} to {max(ratio):.0f}",
        "full_less_torque": "on every path" if len(lower) == len(paths) else "on " + (", ".join(lower) or "no path"),
        "mbf_spiral": g(tuned(result, "operating", "model_based_full", "spiral", sigma), 2),
        "mb_spiral": g(tuned(result, "operating", "model_based", "spiral", sigma), 2),
        "mbf_sine": g(tuned(result, "operating", "model_based_full", "sine", sigma), 2),
        "mb_sine": g(tuned(result, "operating", "model_based", "sine", sigma)),
        "mbf_torque_spiral": g(torque["model_based_full", "spiral"]),
        "mb_torque_spiral": g(torque["model_based", "spiral"]),
    }


def facts(result: StudyResult, record: dict) -> dict[str, str]:
    """Every number the page's prose says, by name (text as the page writes it); plan 2's page has
    its own search and more (`report.study.facts_plan2`)."""
    out: dict[str, str] = {}
    search = _search if result.study.plan < 2 else plan2_facts
    for part in (_header(result, record), _paper_gains(result), search(result), _map(result), _operating(result)):
        out.update(part)
    out.update(more_facts(result))
    return out
