"""The paper's comparison, reproduced and extended: a campaign of tuning jobs and its report.

`run_campaign(Campaign(...))` tunes every controller (in this process or on the service) and
re-simulates the stored best gains on every path (by an `Evaluator`: in this process, or the
command line's helper, which may use the service); `write_report(result, directory)` writes the
tables (CSV and Markdown), the figures (PNG), `report.md` and `campaign.json`, the raw record from
which every number of the report can be recomputed.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from workers.spec.jsonable import finite_json

from .campaign import (
    MAIN_VARIANTS,
    PATHS,
    VARIANTS,
    Campaign,
    CampaignResult,
    Evaluation,
    Tuned,
    Variant,
    evaluate_tuned,
    run_campaign,
)
from .evaluation import Evaluated, Evaluator, LocalEvaluator
from .figures import write_figures
from .tables import to_markdown, write_all
from .tuning import FinishedJob, LocalTuning, TuningBackend

__all__ = [
    "MAIN_VARIANTS",
    "PATHS",
    "VARIANTS",
    "Campaign",
    "CampaignResult",
    "Evaluation",
    "Evaluated",
    "Evaluator",
    "LocalEvaluator",
    "FinishedJob",
    "LocalTuning",
    "TuningBackend",
    "Tuned",
    "Variant",
    "evaluate_tuned",
    "run_campaign",
    "write_report",
    "load_record",
]


def record(result: CampaignResult, *, command: str = "") -> dict:
    """The campaign as JSON fields: its settings, every job (spec, history, result), every evaluation."""
    campaign = dataclasses.asdict(result.campaign)
    jobs = {}  # by spec hash: the sweep's nominal condition reuses the campaign's own jobs
    for job in [*result.tuned.values(), *(j for at in result.sweep.values() for j in at.values())]:
        jobs.setdefault(job.result["spec_hash"], job)
    return {
        "command": command,
        "campaign": campaign,
        "wall_time_s": result.wall_time_s,
        "jobs": [
            {
                "variant": dataclasses.asdict(job.variant),
                "job_id": job.job_id,
                "spec": job.spec,
                "history": job.history,
                "result": job.result,
            }
            for job in jobs.values()
        ],
        "evaluations": [finite_json(dataclasses.asdict(e)) for e in result.evaluations],
    }


def load_record(path) -> dict:
    """Read a `campaign.json` back (e_ms null means a diverged run)."""
    return json.loads(Path(path).read_text())


def write_report(result: CampaignResult, directory, *, command: str = "") -> Path:
    """Write the whole report into `directory`; returns the path of `report.md`."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = write_all(result, directory)
    figures = write_figures(result, directory)
    (directory / "campaign.json").write_text(json.dumps(record(result, command=command), indent=1))
    c = result.campaign
    lines = [
        "# The paper's comparison on this plant",
        "",
        f"Produced by `{command}`." if command else "",
        f"GA: population {c.population}, {c.generations} generations, seed {c.seed}; tuning on the spiral with "
        f"σ = {c.noise_std:g} rad (noise seed 0); evaluations over noise seeds 0-{c.noise_seeds - 1} and without "
        f"noise; engine {c.engine}" + (f"; every path cut to its first {c.duration:g} s" if c.duration else "") + ".",
        f"Wall time {result.wall_time_s:.1f} s.",
        "",
    ]
    for table in written:
        lines += [to_markdown(table), ""]
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    report = directory / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
