"""A path file on the command line: `submit --path FILE.csv` and `path check FILE.csv`.

The file is read here, before anything is sent, by the reader the service uses too
(`workers.spec.path_file`: the standard library only), so a bad file is one line naming its line
and no request is made. Its waypoints become the spec's path: `scenario.trajectory` "waypoints"
and `scenario.trajectory_params.waypoints` (a `duration` there is kept: it takes the head).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from .errors import SpecInputError

__all__ = ["PathUnits", "DEFAULT_PATH_UNITS", "read_path_file", "with_path"]

DEFAULT_PATH_UNITS = "m,rad"

PathUnits = Annotated[
    str,
    typer.Option(
        "--path-units",
        metavar="LENGTH,ANGLE",
        help="The path file's units: m or mm, rad or deg (times are in s), e.g. mm,deg.",
    ),
]


def read_path_file(path: Path, *, units: str, sample_time: float) -> list[list[float]]:
    """The waypoints [t, x, y, z, roll, pitch, yaw] in SI of the CSV file `path`; `sample_time` [s]
    is the job's (the last time must be a whole number of its samples). Raises `SpecInputError`
    naming the file and the line."""
    from workers.spec.path_file import PathFileError, read_waypoints_csv

    try:
        text = path.read_text(encoding="utf-8-sig")  # a spreadsheet's CSV may start with a byte-order mark
    except OSError as exc:
        raise SpecInputError(f"cannot read the path file {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise SpecInputError(f"the path file {path} is not text (UTF-8): {exc.reason}") from exc
    try:
        return read_waypoints_csv(text, units=units, sample_time=sample_time)
    except PathFileError as exc:
        raise SpecInputError(f"the path file {path}: {exc}") from exc


def with_path(spec: dict[str, Any], path: Path, *, units: str) -> dict[str, Any]:
    """`spec` on the waypoints of the path file `path` (read with the spec's sample time)."""
    scenario = spec.setdefault("scenario", {})
    if not isinstance(scenario, dict):
        raise SpecInputError("the spec's 'scenario' must be an object, to set its path")
    sample_time = scenario.get("sample_time", 1e-3)
    if isinstance(sample_time, bool) or not isinstance(sample_time, (int, float)) or not sample_time > 0:
        raise SpecInputError(f"scenario.sample_time must be a positive number of seconds, got {sample_time!r}")
    rows = read_path_file(path, units=units, sample_time=float(sample_time))
    params = scenario.get("trajectory_params") if isinstance(scenario.get("trajectory_params"), dict) else {}
    kept = {"duration": params["duration"]} if "duration" in params else {}
    scenario["trajectory"] = "waypoints"
    scenario["trajectory_params"] = {"waypoints": rows, **kept}
    return spec
