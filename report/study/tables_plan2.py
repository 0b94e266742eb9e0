"""The tables plan 2 adds (`plan2_tables`): the search with its rule and the plausibility bound, what
the paper's magnitudes and ratios need, the friction part and the FIC's structure, the positional
FIC's linear region, the random path tuned whole, computed torque beside the ranking, and the
margins of every shipped gain set. e_MS in deg², σ in rad, as in `report.study.tables`.
"""

from __future__ import annotations

import math

from . import findings as f
from .conditions import shipped
from .families import EXTRA_PAIRS, FRICTION_PAIRS, anchor, comparison, ee_runs
from .output import Table
from .plan import FOUR, FRICTION, FRICTION_VARIANTS, PAPER_E_MS
from .records import select
from .robustness import e_ms_cells
from .run import StudyResult
from .stats import finite_mean, paired_difference

__all__ = ["plan2_tables", "PAPER_SQUARE", "confirming_runs", "reach", "ratio_rows"]

PAPER_SQUARE = {"pid": 78.0, "observer_pd": 52.0}
"""[deg²] the paper's e_MS on the square (its text)."""

RATIOS = (("pid", "model_based"), ("observer_pd", "model_based"), ("pid", "fic"))
"""The paper's ratios of e_MS on the spiral the page checks (A / B)."""


def _points(result: StudyResult) -> list[dict]:
    """Tuned e_MS of the four on the spiral by σ: the search's points (one GA seed, search seeds)."""
    return sorted(result.search, key=lambda p: p["noise_std"])


def reach(result: StudyResult, key: str, target: float) -> float | None:
    """[rad] the smallest σ of the search at which `key`'s tuned e_MS reaches `target` [deg²] (None: none)."""
    for p in _points(result):
        value = p["e_ms"][key]
        if math.isfinite(value) and value >= target:
            return p["noise_std"]
    return None


def ratio_rows(result: StudyResult) -> list[tuple[str, str, float, float]]:
    """(A, B, the largest A / B of the search within the plausibility bound, beyond it)."""
    bound = result.study.plausible_noise
    out = []
    for a, b in RATIOS:
        within, beyond = [], []
        for p in _points(result):
            ratio = p["e_ms"][a] / p["e_ms"][b]
            if math.isfinite(ratio):
                (within if p["noise_std"] <= bound else beyond).append(ratio)
        out.append((a, b, max(within, default=math.nan), max(beyond, default=math.nan)))
    return out


def confirming_runs(result: StudyResult, point: dict) -> int:
    """How many runs confirmed a σ: search seeds × the GA seeds tuned there × the four (a record
    from before the seeds were added one at a time tuned them all)."""
    seeds = point.get("confirm_ga_seeds", result.study.ga_seeds_operating)
    return len(result.study.search_seeds) * seeds * len(point["confirm_diverged"])


def _confirming(result: StudyResult, point: dict) -> str:
    lost = sum(point["confirm_diverged"].values())
    seeds = point.get("confirm_ga_seeds", result.study.ga_seeds_operating)
    return f"{lost} of {confirming_runs(result, point)} ({seeds} GA seeds)"


def _search(result: StudyResult) -> Table:
    rows = []
    for p in _points(result):
        role = "operating point" if p["noise_std"] == result.operating_noise else ""
        if p.get("rejected"):
            role = f"rejected: {p['rejected']}"
        lost = p.get("confirm_diverged") or {}
        rows.append(
            (
                p["noise_std"],
                *(p["e_ms"][k] for k in FOUR),
                p["distance"],
                sum(p.get("diverged", {}).values()),
                _confirming(result, p) if lost else "",
                p.get("plausible", p["noise_std"] <= result.study.plausible_noise),
                role,
            )
        )
    seeds = result.study.search_seeds
    return Table(
        "search",
        "The operating-point search: the four tuned on the spiral at σ (one GA seed), e_MS [deg²] on the "
        f"search seeds {min(seeds)} to {max(seeds)}",
        (
            "σ [rad]",
            *(f.variant(k).title for k in FOUR),
            "distance",
            "diverged",
            "its GA seeds diverged",
            "plausible",
            "",
        ),
        rows,
        note="distance: the mean squared log10 ratio to the paper's e_MS (PID 55, FIC 20, observer-PD 12, model-based "
        "4 or 7); diverged: the one GA seed's runs that diverged (a σ with any is not picked); its GA seeds "
        "diverged: at the σ picked, the four tuned with the operating point's GA seeds, added one at a time until "
        "a run diverges, their runs on the search seeds that diverged, of those run (a σ with any is rejected). "
        "plausible: σ within the bound of "
        f"{result.study.plausible_noise:g} rad. The search seeds are disjoint from the evaluation seeds of every "
        "other table.",
    )


def _magnitudes(result: StudyResult) -> Table:
    bound, sigma = result.study.plausible_noise, anchor(result)
    rows = []
    for key in FOUR:
        for target in PAPER_E_MS[key]:
            at = reach(result, key, target)
            rows.append(
                (
                    f"{f.label(key)} e_MS",
                    target,
                    f.summary(result, "map", key, "spiral", sigma)[0],
                    "" if at is None else at,
                    "within" if at is not None and at <= bound else ("beyond" if at is not None else "nowhere"),
                )
            )
    for a, b, within, beyond in ratio_rows(result):
        low = min(PAPER_E_MS[a]) / max(PAPER_E_MS[b])
        high = max(PAPER_E_MS[a]) / min(PAPER_E_MS[b])
        where = "within" if within >= low else ("beyond" if beyond >= low else "nowhere")
        rows.append((f"{f.short(a)} / {f.short(b)}", f"{low:.2g} to {high:.2g}", within, beyond, where))
    return Table(
        "magnitudes",
        f"The paper's magnitudes and ratios on the spiral: reached within the plausibility bound (σ ≤ {bound:g} rad) "
        "or only beyond it",
        (
            "figure",
            "paper",
            f"here at σ = {sigma:g} (ratios: most within)",
            "first σ reached (ratios: most beyond)",
            "",
        ),
        rows,
        note=f"e_MS rows: the tuned mean at the plausible anchor σ = {sigma:g} rad (the map, every GA seed), and the "
        "smallest σ of the search at which the tuned e_MS reaches the paper's figure; ratio rows: the largest ratio "
        "of the search's tuned e_MS within the bound and beyond it. within / beyond / nowhere: where the paper's "
        "figure (its lower end for a ratio) is first reached.",
    )


def _square(result: StudyResult) -> Table:
    rows = []
    for noise in sorted({e.noise_std for e in select(result.evaluations, what="paper", variant="pid")}):
        cells, means = {}, {}
        for path in ("spiral", "square"):
            [entry] = select(result.evaluations, what="paper", variant="pid", path=path, noise_std=noise)
            means[path], diverged = finite_mean(entry.e_ms[0])
            runs = len(entry.e_ms[0])
            if not math.isfinite(means[path]):
                cells[path] = f"all {runs} diverged"
            elif diverged:
                cells[path] = f"{means[path]:.4g} ({diverged} of {runs} diverged)"
            else:
                cells[path] = means[path]
        ratio = means["square"] / means["spiral"] if all(map(math.isfinite, means.values())) else ""
        rows.append((noise, cells["spiral"], cells["square"], ratio))
    paper = PAPER_SQUARE["pid"] / PAPER_E_MS["pid"][0]
    return Table(
        "square",
        "The cross-check on the square: the paper's PID gains (Table 4), e_MS [deg²] by σ",
        ("σ [rad]", "spiral", "square", "square / spiral"),
        rows,
        note=f"the paper: spiral {PAPER_E_MS['pid'][0]:g}, square {PAPER_SQUARE['pid']:g}, a ratio of {paper:.2f}; "
        "mean over the evaluation seeds where stable.",
    )


def _friction(result: StudyResult) -> Table:
    rows = []
    for noise in result.study.friction_noise:
        for v in FRICTION_VARIANTS:
            rows.append((noise, v.label, *e_ms_cells(result, "friction", v.key, "spiral", noise), ""))
        entry = f.entry_of(result, "friction", FRICTION_VARIANTS[1].key, "spiral", noise, what="frictionless")
        runs = [x for i in range(len(entry.e_ms)) for x in entry.noisy(i)]
        rows.append((noise, f"{FRICTION_VARIANTS[1].label}'s gains, b = 0", *_runs_cells(runs), "same gains"))
        for a, b in FRICTION_PAIRS:
            c = comparison(result, "friction", ("tuned", "friction", noise, "spiral", a, b))
            rows.append((noise, f"{f.label(a)} − {f.label(b)}", c.mean, math.nan, c.text(), c.verdict_text("A", "B")))
    return Table(
        "friction",
        f"Actuator friction b = {FRICTION:g} N·m·s/rad for all four (the FIC in the paper's incremental form), "
        "spiral, e_MS [deg²]",
        ("σ [rad]", "controller", "tuned mean", "tuned std", "tuned diverged", ""),
        rows,
        note="tuned: mean ± sample std over GA seeds (each seed's stable runs' mean); the incremental FIC tuned on the "
        "frictionless plant beside them; 'same gains': the friction-tuned incremental FIC's gains run on the "
        "frictionless plant. Differences over GA seeds, Welch's raw 95 % interval, verdicts Holm-adjusted within "
        "the friction family.",
    )


def _runs_cells(runs: list) -> tuple:
    mean, diverged = finite_mean(runs)
    return mean, math.nan, f"{diverged}/{len(runs)}" if diverged else ""


def _structure(result: StudyResult) -> Table:
    rows = []
    for row in result.extras.get("fic_structure", []):
        source = "the paper's Table 4" if row["gains"] == "paper" else f"{f.label(row['gains'])}, shipped"
        rows.append((source, row["noise_std"] or "", row["rho_frictionless"], row["rho_friction"]))
    return Table(
        "fic_structure",
        "The incremental FIC's linear region as a discrete closed loop: spectral radius ρ, worst frozen pose "
        "of the spiral",
        ("gains", "tuned at σ [rad]", "ρ, b = 0", f"ρ, b = {FRICTION:g}"),
        rows,
        note="ρ ≥ 1: the linear loop is not asymptotically stable at some pose; in the linear region DU = E + DE, "
        "so the incremental FIC is a PI on the joints' inertia. The simulations beside it: the friction table.",
    )


def _linear(result: StudyResult) -> Table:
    rows = []
    for row in result.extras.get("fic_linear", []):
        pid = f.tuned_of(result, row["part"], "pid", row["path"], row["noise_std"])
        gains = pid.jobs[shipped(pid)].gains
        rows.append(
            (
                row["part"],
                row["noise_std"],
                row["path"],
                row["S_e"],
                row["S_d"],
                row["S_u"],
                row["kp"],
                gains["K_P"][0],
                row["kd"],
                gains["K_D"][0],
                row["outside_share"],
            )
        )
    return Table(
        "fic_linear",
        "The positional FIC's shipped gains: in its linear region a PD (K_P = S_e·S_u, K_D = S_d·S_u), beside PID's",
        ("part", "σ [rad]", "path", "S_e", "S_d", "S_u", "S_e·S_u", "PID K_P", "S_d·S_u", "PID K_D", "outside share"),
        rows,
        note="outside share: the samples × joints of the shipped gains' run on the first evaluation seed at which an "
        "input saturates or DU ≠ E + DE (`report.study.fic_loop`). Gains in SI (per joint, shared).",
    )


def _random(result: StudyResult) -> Table:
    rows = []
    sigmas = [(s, "random") for s in result.study.random_noise] + [(result.operating_noise, "operating")]
    for noise, part in sigmas:
        values = []
        for key in FOUR:
            values += e_ms_cells(result, part, key, "random", noise)
        late = paired_difference(
            ee_runs(result, "fic", "random", "ee_rms_late", part, noise),
            ee_runs(result, "pid", "random", "ee_rms_late", part, noise),
        )
        rows.append((noise, part, *values, late.text()))
    headers = []
    for k in FOUR:
        headers += [f"{f.label(k)} mean", f"{f.short(k)} std", f"{f.short(k)} diverged"]
    return Table(
        "random",
        "The random path tuned on its whole length, e_MS [deg²]",
        ("σ [rad]", "part", *headers, "FIC − PID, last third [m]"),
        rows,
        note="tuned mean ± sample std over GA seeds; the operating point's row is its random path (tuned whole too). "
        "The last column: the shipped gains' end-effector RMS error over the last third, paired over the "
        "evaluation seeds, a raw 95 % interval (the claims table decides it at the plausible anchor).",
    )


def _computed_torque(result: StudyResult) -> Table:
    rows = []
    cells = [("map", s, p) for s in result.study.map_noise for p in result.study.map_paths]
    cells += [("operating", result.operating_noise, p) for p in result.study.paths]
    for part, noise, path in cells:
        ct = e_ms_cells(result, part, "computed_torque", path, noise)
        verdicts = []
        for a, b in EXTRA_PAIRS:
            if f.entry_of(result, part, b, path, noise) is None:
                continue
            c = comparison(result, "extra", ("tuned", part, noise, path, a, b))
            verdicts.append(f"{f.short(b)}: {c.text()}: {c.verdict_text('CT', f.short(b))}")
        mb = f.summary(result, part, "model_based", path, noise)[0]
        rows.append((part, noise, path, *ct, mb, ct[0] / mb, "; ".join(verdicts)))
    return Table(
        "computed_torque",
        "Computed torque beside the ranking (not in it): tuned e_MS [deg²] against model-based",
        (
            "part",
            "σ [rad]",
            "path",
            "CT mean",
            "CT std",
            "CT diverged",
            "MB mean",
            "CT / MB",
            "CT − other over GA seeds",
        ),
        rows,
        note="computed torque: τ = M_q(ψ_ref)(ψ''_ref + K_D ê' + K_P ê) + n, the observer-PD's observer; "
        "Welch's raw 95 % interval over GA seeds, verdicts Holm-adjusted within their own family.",
    )


def _margins(result: StudyResult) -> Table:
    rows = []
    for row in result.extras.get("margins", []):
        c = row["condition"]
        k = row["gain_factor_range"] or [None, None]
        rows.append(
            (
                c["part"],
                f.label(c["variant"]),
                c["path"],
                c["noise_std"],
                c["torque_rms_max"] or "",
                row["stable"],
                row["disk_margin"],
                row["disk_gain_margin_db"],
                row["disk_phase_margin_deg"],
                k[0],
                k[1],
                row["delay_margin_samples"],
                row["spectral_radius_max"],
            )
        )
    return Table(
        "margins",
        "Stability margins of every shipped gain set (the linearised loops of docs/model.md, frozen every 0.1 s)",
        (
            "part",
            "controller",
            "path",
            "σ [rad]",
            "RMS τ limit",
            "stable",
            "disk α",
            "disk GM [dB]",
            "disk PM [°]",
            "k_min",
            "k_max",
            "delay margin [samples]",
            "ρ max",
        ),
        rows,
        note="`sim.margins.loop_margins` on each shipped job's nominal scenario; an empty cell: infinite or, for an "
        "unstable loop, none.",
    )


def plan2_tables(result: StudyResult) -> list[Table]:
    """The tables plan 2 adds, in the order its page shows them."""
    return [
        _search(result),
        _magnitudes(result),
        _square(result),
        _friction(result),
        _structure(result),
        _linear(result),
        _random(result),
        _computed_torque(result),
        _margins(result),
    ]
