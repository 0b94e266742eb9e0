"""The study's record and report files: `write_study` writes the tables (CSV, Markdown), the
figures and `study.json.gz` (every job, superseded ones included, every evaluation, the search);
`load_study` reads the record back into a `StudyResult`, from which every table and figure is
computed again.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
from pathlib import Path

from sim.engines.rounding import fingerprint
from workers.spec.jsonable import finite_json

from ..evaluation import Evaluator
from .curves import figure_curves
from .facts import covers
from .output import write_tables
from .page import write_page
from .plan import Condition, Study
from .records import Job, Tuned, evaluation_from_json
from .run import StudyResult
from .tables import study_tables

__all__ = ["RECORD", "write_study", "render_study", "load_study", "study_of", "record"]

RECORD = "study.json.gz"


def record(result: StudyResult, *, command: str = "") -> dict:
    """The study as JSON fields. Jobs are listed once (by spec hash); conditions name theirs.
    `rounding` is `sim.engines.rounding.fingerprint()` where the study ran: its jobs and its
    saturated or noisy evaluations come out otherwise where the engine rounds otherwise."""
    jobs: dict[str, Job] = {}
    conditions = []
    for tuned in result.tuned.values():
        for job in [*tuned.superseded, *tuned.jobs]:
            jobs.setdefault(job.spec_hash, job)
        conditions.append(
            {
                "condition": tuned.condition.as_json(),
                "boxes": tuned.boxes,
                "jobs": [job.spec_hash for job in tuned.jobs],
                "superseded": [job.spec_hash for job in tuned.superseded],
                "inherited": tuned.inherited,
            }
        )
    return {
        "command": command,
        "rounding": fingerprint(),
        "study": dataclasses.asdict(result.study),
        "wall_time_s": result.wall_time_s,
        "operating_noise": result.operating_noise,
        "effort_limit": result.effort_limit,
        "sensitive_setting": result.sensitive_setting,
        "search": result.search,
        "conditions": conditions,
        "jobs": [job.as_json() for job in jobs.values()],
        "evaluations": [e.as_json() for e in result.evaluations],
        "curves": result.curves,
        "extras": result.extras,
    }


def _tuple(value):
    return tuple(_tuple(v) for v in value) if isinstance(value, list) else value


def _search_row(row: dict) -> dict:
    """A search point as written (a diverged e_MS or distance is JSON null) back with inf."""
    inf = float("inf")
    return {
        **row,
        "noise_std": row["noise_std"],
        "e_ms": {k: inf if v is None else v for k, v in row["e_ms"].items()},
        "distance": inf if row["distance"] is None else row["distance"],
    }


def load_study(path) -> tuple[StudyResult, dict]:
    """A written record back as the `StudyResult` it was written from (typed records), and the
    record itself (JSON fields)."""
    data = json.loads(gzip.decompress(Path(path).read_bytes()))
    return study_of(data), data


def study_of(data: dict) -> StudyResult:
    """A record's JSON fields as the `StudyResult` it was written from."""
    # a record written before plans were numbered is of plan 1
    study = Study(
        **{"plan": 1, "path_tuning_seeds": (), **{name: _tuple(value) for name, value in data["study"].items()}}
    )
    jobs = {job["result"]["spec_hash"]: Job.from_json(job) for job in data["jobs"]}
    tuned = {}
    for entry in data["conditions"]:
        condition = Condition.from_json(entry["condition"])
        tuned[condition] = Tuned(
            condition=condition,
            jobs=[jobs[h] for h in entry["jobs"]],
            boxes=entry["boxes"],
            superseded=[jobs[h] for h in entry["superseded"]],
            inherited=entry["inherited"],
        )
    return StudyResult(
        study=study,
        tuned=tuned,
        evaluations=[evaluation_from_json(e) for e in data["evaluations"]],
        search=[_search_row(row) for row in data["search"]],
        operating_noise=data["operating_noise"],
        effort_limit=data["effort_limit"],
        sensitive_setting=data["sensitive_setting"],
        wall_time_s=data["wall_time_s"],
        curves=data.get("curves", {}),
        extras=data.get("extras", {}),
    )


def write_study(
    result: StudyResult, directory, *, command: str = "", figures: bool = True, evaluator: Evaluator | None = None
) -> list:
    """Write the study's record, tables, figures and page (`report.study.page`) into `directory`
    (the page beside it); returns its tables. The figures' curves are simulated here (by
    `evaluator`, default in this process) if the result has none yet, and kept in the record."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    if not result.curves and figures:
        result.curves = figure_curves(result, evaluator)
    data = finite_json(record(result, command=command))
    text = json.dumps(data, allow_nan=False)
    (directory / RECORD).write_bytes(gzip.compress(text.encode(), mtime=0))  # first: all the rest comes from it
    return render_study(result, data, directory, figures=figures)


def render_study(result: StudyResult, data: dict, directory, *, figures: bool = True) -> list:
    """Write the tables, figures and page (where the study `covers` what the page names) of a study
    into `directory` from its result and record alone (nothing tuned, nothing simulated); returns its tables."""
    directory = Path(directory)
    tables = write_tables(study_tables(result), directory)
    if figures:
        from .figures import write_study_figures  # deferred for start-up speed: matplotlib only to draw

        write_study_figures(result, directory)
    if covers(result):  # a reduced study lacks conditions the page's prose names: tables and figures only
        write_page(result, data, directory)
    return tables
