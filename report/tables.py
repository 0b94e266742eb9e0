"""The report's tables, computed from a `CampaignResult`: rows of plain values, then CSV or Markdown.

Each table is a `Table(name, title, headers, rows)`; rows hold numbers (floats, ints) or text, and
the writers format them. e_MS is in deg² (Eq. 13), errors in mm and deg, torques in N·m.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Sequence

import numpy as np

from .campaign import MAIN_VARIANTS, PATHS, PLANT_CHANGES, CampaignResult, mean_std

__all__ = ["Table", "tables", "to_csv", "to_markdown", "ranking"]


@dataclasses.dataclass(frozen=True)
class Table:
    name: str  # file stem
    title: str
    headers: tuple[str, ...]
    rows: list[tuple]
    note: str = ""

    def __post_init__(self):
        for row in self.rows:
            if len(row) != len(self.headers):
                raise ValueError(f"table {self.name}: a row has {len(row)} values for {len(self.headers)} columns")


def _fmt(value) -> str:
    if isinstance(value, bool) or value is None:
        return "" if value is None else ("yes" if value else "no")
    if isinstance(value, float):
        if math.isinf(value):
            return "diverged"
        if math.isnan(value):
            return ""
        return f"{value:.4g}"
    return str(value)


def to_csv(table: Table) -> str:
    """CSV text: full precision (repr) for floats, so the numbers can be checked exactly."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(table.headers)
    for row in table.rows:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return out.getvalue()


def to_markdown(table: Table, *, pair_std: bool = True) -> str:
    """A Markdown table; columns named `… std` are folded into the column before them as `mean ± std`."""
    headers, columns = [], []
    for i, header in enumerate(table.headers):
        if pair_std and header.endswith(" std") and columns:
            columns[-1] = (columns[-1][0], i)
            continue
        headers.append(header.removesuffix(" mean"))
        columns.append((i, None))
    lines = [f"**{table.title}**", "", "| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in table.rows:
        cells = []
        for i, j in columns:
            text = _fmt(row[i])
            if j is not None and isinstance(row[j], float) and math.isfinite(row[j]) and math.isfinite(row[i]):
                text += f" ± {_fmt(row[j])}"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    if table.note:
        lines += ["", table.note]
    return "\n".join(lines) + "\n"


def _label(result: CampaignResult, key: str) -> str:
    return result.tuned[key].variant.label


def _tuning(result: CampaignResult) -> Table:
    names = sorted({n for t in result.tuned.values() for n in t.result["gains"]})
    rows = []
    for key, job in result.tuned.items():
        gains = job.result["gains"]
        last = job.history[-1]
        rows.append(
            (
                _label(result, key),
                job.result["cost"],
                job.result["e_ms"] if job.result["e_ms"] is not None else math.inf,
                *[gains[n][0] if n in gains else None for n in names],
                ", ".join(job.result["at_bound"]) or "-",
                last["evaluations"],
                last["elapsed_s"],
            )
        )
    return Table(
        "tuning",
        "GA result per controller (spiral, tuning noise seed 0)",
        ("controller", "best J", "e_MS [deg²]", *names, "at bound", "evaluations", "time [s]"),
        rows,
        "Gains in SI units, one value shared by the six joints (layout `shared`).",
    )


def _nominal(result: CampaignResult) -> Table:
    rows = []
    for key in result.tuned:
        for path in PATHS:
            noisy = [e for e in result.select(variant=key, path=path, condition="nominal") if e.seed is not None]
            clean = [e for e in result.select(variant=key, path=path, condition="nominal") if e.seed is None]
            mean, std = mean_std([e.e_ms for e in noisy])
            rows.append(
                (
                    _label(result, key),
                    path,
                    mean,
                    std,
                    clean[0].e_ms,
                    float(np.mean([e.torque_rms for e in noisy])),
                    max(e.torque_peak for e in noisy),
                    sum(e.diverged for e in noisy),
                )
            )
    n = result.campaign.noise_seeds
    return Table(
        "e_ms",
        f"Joint tracking error e_MS [deg²] per controller and path: σ = {result.campaign.noise_std:g} rad over "
        f"{n} noise seeds (mean ± std), and without noise; torque effort with noise",
        (
            "controller",
            "path",
            "e_MS mean",
            "e_MS std",
            "e_MS no noise",
            "RMS τ [N·m]",
            "peak τ [N·m]",
            "diverged runs",
        ),
        rows,
        "RMS τ: the mean over the seeds of the largest per-joint RMS torque; peak τ: the largest |τ| of any joint "
        "and seed (τ_max = 2000 N·m).",
    )


def sine_peak_errors(result: CampaignResult) -> dict[str, np.ndarray]:
    """Per variant: the peak |X - X_ref| per axis on the sine without noise, (6,) [mm ×3, deg ×3]."""
    out = {}
    for key in result.tuned:
        s = result.series[(key, "sine", "clean")]
        error = np.nanmax(np.abs(s.X[:, 0] - s.X_ref[:, 0]), axis=0)
        out[key] = error * np.array([1e3, 1e3, 1e3, 180 / np.pi, 180 / np.pi, 180 / np.pi])
    return out


def _sine(result: CampaignResult) -> Table:
    peaks = sine_peak_errors(result)
    rows = [(_label(result, key), *map(float, peak)) for key, peak in peaks.items()]
    return Table(
        "sine_peak_error",
        "Peak end-effector tracking error on the 3 Hz sine without noise (paper's Fig. 6)",
        ("controller", "x [mm]", "y [mm]", "z [mm]", "roll [deg]", "pitch [deg]", "yaw [deg]"),
        rows,
    )


def _robustness(result: CampaignResult) -> Table:
    rows = []
    for key in result.tuned:
        nominal = [e.e_ms for e in result.select(variant=key, path="spiral", condition="nominal") if e.seed is not None]
        base, _ = mean_std(nominal)
        for change in PLANT_CHANGES:
            runs = [e for e in result.select(variant=key, condition="plant", plant_change=change) if e.seed is not None]
            mean, std = mean_std([e.e_ms for e in runs])
            rows.append(
                (
                    _label(result, key),
                    f"{change:+.0%}",
                    mean,
                    std,
                    mean / base if base else math.nan,
                    float(np.mean([e.torque_rms for e in runs])),
                )
            )
    return Table(
        "robustness",
        "Robustness: the plant's platform mass and inertia changed, the feedforward's model not (spiral, with noise)",
        ("controller", "plant change", "e_MS mean", "e_MS std", "e_MS / nominal", "RMS τ [N·m]"),
        rows,
        "Only the model-based controller uses the model; the others see the same heavier or lighter plant.",
    )


def ranking(e_ms: dict[str, float]) -> tuple[list[str], bool, bool]:
    """Controllers from best to worst e_MS, and the paper's two claims: model-based best, PID worst."""
    order = sorted(e_ms, key=lambda k: e_ms[k])
    return order, order[0] == "model_based", order[-1] == "pid"


def _sweep(result: CampaignResult) -> Table | None:
    if not result.sweep:
        return None
    rows = []
    keys = [v.key for v in MAIN_VARIANTS]
    for (noise_std, friction), jobs in sorted(result.sweep.items()):
        for path in ("spiral", "square"):
            means = {}
            for key in keys:
                runs = result.select(job=jobs[key].result["spec_hash"], condition="sweep", path=path)
                means[key] = mean_std([e.e_ms for e in runs if e.seed is not None])[0]
            order, best, worst = ranking(means)
            ratio = means["pid"] / means["model_based"] if means["model_based"] else math.nan
            rows.append((noise_std, friction, path, *[means[k] for k in keys], " < ".join(order), best, worst, ratio))
    return Table(
        "sweep",
        "Sweep: each condition tunes all four controllers anew; e_MS [deg²], mean over the noise seeds",
        (
            "σ [rad]",
            "b [N·m·s/rad]",
            "path",
            *keys,
            "ranking (best first)",
            "model-based best",
            "PID worst",
            "PID / model-based",
        ),
        rows,
        "The paper's ranking: model-based best, PID worst; its spiral ratio PID / model-based is 55 / 4 ≈ 14 "
        "(abstract) or 55 / 7 ≈ 8 (body).",
    )


def tables(result: CampaignResult) -> list[Table]:
    """Every table of the report, in the order the report shows them."""
    found = [_tuning(result), _nominal(result), _sine(result), _robustness(result), _sweep(result)]
    return [t for t in found if t is not None]


def write_all(result: CampaignResult, directory, *, tables_: Sequence[Table] | None = None) -> list[Table]:
    """Write each table as `<name>.csv` and `<name>.md` into `directory`."""
    from pathlib import Path

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = list(tables_ or tables(result))
    for table in written:
        (directory / f"{table.name}.csv").write_text(to_csv(table))
        (directory / f"{table.name}.md").write_text(to_markdown(table))
    return written
