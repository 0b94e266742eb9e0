"""The operating-point search: the σ at which the tuned e_MS on the spiral come closest to the
paper's (`distance`), scored on the study's search seeds, and held to its own divergence rule.

The rule: a σ at which a tuned controller diverges on a search seed is not an operating point.
Plan 1 applied it to the search's one GA seed only, so the σ it picked could still diverge with
the operating point's other GA seeds. Plan 2 applies it to the picked σ's own GA seeds too: the
paper's four are tuned there with all of them (the operating point's spiral jobs, which the
operating point then finds in the cache), scored on the search seeds, and if any run diverges the
σ is rejected and the search falls back to its next best point (`Study.fallbacks` times). The
search seeds are disjoint from the evaluation seeds, so the operating point is reported on runs
that did not choose it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .plan import FOUR, PAPER_E_MS, Condition
from .records import Evaluation, Tuned

__all__ = ["SEARCH_VARIANTS", "distance", "search", "signif"]

SEARCH_VARIANTS = FOUR
"""The paper's four controllers: those the operating-point search matches to the paper's e_MS,
and those compared at equal effort and re-tuned under a realism setting."""


def distance(e_ms: dict[str, float]) -> float:
    """How far tuned e_MS [deg²] on the spiral are from the paper's: the mean over the four
    controllers of the squared log10 ratio (model-based: the nearer of its two figures)."""
    terms = []
    for key in SEARCH_VARIANTS:
        value = e_ms[key]
        if not math.isfinite(value) or value <= 0:
            return math.inf
        terms.append(min(math.log10(value / p) ** 2 for p in PAPER_E_MS[key]))
    return float(np.mean(terms))


def signif(value: float, digits: int = 2) -> float:
    return float(f"{value:.{digits}g}")


def _seeds(study) -> list[int]:
    return list(study.search_seeds if study.plan >= 2 else study.evaluation_seeds)


def search(run, first: dict) -> tuple[list[dict[str, Any]], float]:
    """The search's points (σ ascending: e_MS of the four, distance, and in plan 2 the diverged
    runs, whether σ is plausible, and why a point was rejected) and the σ it picks."""
    study = run.study
    points: dict[float, dict[str, Any]] = {}
    seeds = _seeds(study)

    def measure(tuned: dict) -> None:
        by_noise: dict[float, dict[str, float]] = {}
        lost: dict[float, dict[str, int]] = {}
        for c, t in tuned.items():
            entry = run.evaluate_tuned(t, seeds=seeds)
            by_noise.setdefault(c.noise_std, {})[c.variant] = run.noisy_mean(entry)
            lost.setdefault(c.noise_std, {})[c.variant] = sum(v is None for v in entry.noisy(0))
        for noise, e_ms in by_noise.items():
            points[noise] = {"noise_std": noise, "e_ms": e_ms, "distance": distance(e_ms)}
            if study.plan >= 2:
                points[noise].update(diverged=lost[noise], plausible=noise <= study.plausible_noise, rejected=None)

    def open_points() -> list[float]:
        return sorted(s for s in points if points[s].get("rejected") is None)

    def refine(sigmas: list[float], what: str) -> None:
        wanted = [
            (Condition(part="search", variant=v, path="spiral", noise_std=s), 1)
            for s in sigmas
            for v in SEARCH_VARIANTS
        ]
        measure(run.tune(wanted, what, starts=_nearest_boxes(run, wanted)))

    measure(first)
    for step in range(study.search_steps):
        ordered = open_points()
        best = min(ordered, key=lambda s: points[s]["distance"])
        i = ordered.index(best)
        new = []
        for j in (i - 1, i + 1):
            if 0 <= j < len(ordered):
                candidate = signif(math.sqrt(best * ordered[j]))
                if candidate not in points and candidate not in new:
                    new.append(candidate)
        if not new:
            break
        refine(new, f"operating-point search, step {step + 1}")
    sigma = min(open_points(), key=lambda s: points[s]["distance"])
    if study.plan >= 2:
        sigma = _confirmed(run, points, sigma, seeds, refine)
    return [points[s] for s in sorted(points)], sigma


def _extended(run, entry: Evaluation | None, tuned: Tuned, seeds: list[int]) -> Evaluation:
    """The condition's "search:confirm" evaluation with the GA seeds `tuned` added since `entry`
    (None: all of them) evaluated and appended: one record per condition, each run simulated once."""
    done = len(entry.jobs) if entry is not None else 0
    new = run.evaluate_tuned(dataclasses.replace(tuned, jobs=tuned.jobs[done:]), what="search:confirm", seeds=seeds)
    if entry is None:
        return new
    run.evaluations.pop()  # `new`, appended last
    merged = dataclasses.replace(
        entry,
        jobs=entry.jobs + new.jobs,
        e_ms=entry.e_ms + new.e_ms,
        diverged_at=entry.diverged_at + new.diverged_at,
        torque_rms=entry.torque_rms + new.torque_rms,
    )
    run.evaluations[next(i for i, e in enumerate(run.evaluations) if e is entry)] = merged
    return merged


def _nearest_boxes(run, wanted: list[tuple[Condition, int]]) -> dict[Condition, dict[str, list[float]]]:
    """Each new search condition's start box: the box its controller ended in at the nearest σ
    (in log σ) searched before, where that one left the default box. Gains that ended at a bound
    there would at the neighbouring σ too, and a pilot run in the default box would only show it
    again, on the search's critical path."""
    searched = [(c, t) for c, t in run.tuned.items() if c.part == "search" and c.path == "spiral"]
    out = {}
    for c, _ in wanted:
        mine = [(s, t) for s, t in searched if s.variant == c.variant]
        near = [(abs(math.log(c.noise_std / s.noise_std)), s.noise_std, t) for s, t in mine]
        if near:
            _, _, tuned = min(near, key=lambda x: x[:2])
            if tuned.boxes:
                out[c] = tuned.boxes[-1]
    return out


def _confirmed(run, points: dict, sigma: float, seeds: list[int], refine) -> float:
    """The picked σ, or the next best one, whose four controllers tuned with every GA seed of the
    operating point stay stable on every search seed.

    The GA seeds are added one at a time (the four controllers' jobs of one seed together), and a σ
    is rejected at the first seed whose runs diverge: a σ the rule rejects costs the seeds it took
    to show it, not all of them. The σ it accepts has been confirmed with all of them. Where the next
    best σ lies more than `Study.search_gap` below a rejected one, the σ halfway between them (in
    log σ) is searched first (`refine`, four jobs) and confirmed instead where it comes closer: the
    rule's boundary is found to the search's resolution, not to the first grid's."""
    study = run.study
    n = study.seeds_at(sigma, sigma)
    for attempt in range(study.fallbacks + 1):
        searched = {c.variant: t for c, t in run.tuned.items() if c.part == "search" and c.noise_std == sigma}
        conditions = [Condition(part="operating", variant=v, path="spiral", noise_std=sigma) for v in SEARCH_VARIANTS]
        from_box = {c: searched[c.variant].boxes[-1] for c in conditions if searched[c.variant].boxes}
        entries: dict[Condition, Evaluation] = {}
        for upto in range(min(2, n), n + 1):
            tuned = run.tune(
                [(c, upto) for c in conditions],
                f"operating point's GA seeds 1 to {upto} at σ = {sigma:g} (the search's rule)",
                starts=from_box,
            )
            for c, t in tuned.items():
                entries[c] = _extended(run, entries.get(c), t, seeds)
            lost = {
                c.variant: sum(v is None for i in range(len(e.e_ms)) for v in e.noisy(i)) for c, e in entries.items()
            }
            points[sigma].update(confirm_diverged=lost, confirm_ga_seeds=upto)
            if any(lost.values()):
                break
        if not any(lost.values()) or attempt == study.fallbacks:
            return sigma
        points[sigma]["rejected"] = "its GA seeds diverge on the search seeds"
        for c in list(tuned):  # kept in the record, out of the operating point's tables
            moved = dataclasses.replace(c, part="rejected")
            run.tuned[moved] = dataclasses.replace(run.tuned.pop(c), condition=moved)
        for i, e in enumerate(run.evaluations):
            if e.what == "search:confirm" and e.condition in tuned:
                run.evaluations[i] = dataclasses.replace(
                    e, part="rejected", condition=dataclasses.replace(e.condition, part="rejected")
                )
        finite = [s for s in points if points[s]["rejected"] is None and math.isfinite(points[s]["distance"])]
        if not finite:
            return sigma
        rejected, sigma = sigma, min(finite, key=lambda s: points[s]["distance"])
        middle = signif(math.sqrt(rejected * sigma))
        if sigma * study.search_gap < rejected and middle not in points:
            refine([middle], f"operating-point search between σ = {sigma:g} and the rejected {rejected:g}")
            if points[middle]["distance"] < points[sigma]["distance"]:
                sigma = middle
        n = study.seeds_at(sigma, sigma)
        run.log(f"operating point: σ rejected, falling back to σ = {sigma:g}")
    return sigma
