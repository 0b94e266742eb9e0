"""A path file: waypoints as CSV, read into the rows of a `waypoints` path, every fault naming its line.

The file has a header `t,x,y,z,roll,pitch,yaw` (`sim.names.WAYPOINT_COLUMNS`, in any case, spaces
allowed) and one waypoint per line, times in s; positions in m and angles in rad, or in the units
`units` names (`"mm,deg"`, the common alternative). Blank lines are skipped. What makes a file bad,
each a `PathFileError` naming the line: no header, a missing or extra column, a line with another
number of values, a value that is not a finite number, a first time that is not 0, times that do
not increase, a last time (the path's length) off the sample grid, fewer than 2 or more than
`sim.names.MAX_WAYPOINTS` waypoints.

The standard library and `sim.names` only: the command line reads a file with it before it sends
anything, and the service's `POST /paths/check` reads an uploaded one with it, so both answer alike.
"""

from __future__ import annotations

import csv
import io
import math

from sim.names import MAX_WAYPOINTS, WAYPOINT_COLUMNS

__all__ = ["PathFileError", "PATH_UNITS", "DEFAULT_UNITS", "parse_units", "read_waypoints_csv"]

PATH_UNITS = {"length": {"m": 1.0, "mm": 1e-3}, "angle": {"rad": 1.0, "deg": math.pi / 180.0}}
"""The units a path file's positions and angles may be in, with their factor to SI."""

DEFAULT_UNITS = "m,rad"

_HEADER = ",".join(WAYPOINT_COLUMNS)
_WHOLE_SAMPLES_RTOL = 1e-9  # as sim's check of a duration (`sim._checks.WHOLE_SAMPLES_RTOL`)


class PathFileError(ValueError):
    """A path file that cannot be a path: `line` (1 is the header; None: the file as a whole) and
    `message`, which says what is wrong there; str() gives both."""

    def __init__(self, line: int | None, message: str):
        self.line = line
        self.message = message
        super().__init__(message if line is None else f"line {line}: {message}")


def parse_units(units: str) -> tuple[float, float]:
    """(factor of lengths, factor of angles) to SI from `units`, "LENGTH,ANGLE" such as "mm,deg"."""
    length, sep, angle = units.replace(" ", "").lower().partition(",")
    if not sep or length not in PATH_UNITS["length"] or angle not in PATH_UNITS["angle"]:
        lengths, angles = "|".join(PATH_UNITS["length"]), "|".join(PATH_UNITS["angle"])
        raise PathFileError(None, f"units must read LENGTH,ANGLE, LENGTH {lengths} and ANGLE {angles}, got {units!r}")

    return PATH_UNITS["length"][length], PATH_UNITS["angle"][angle]


def _header(fields: list[str]) -> None:
    names = [field.strip().lower() for field in fields]
    if names == list(WAYPOINT_COLUMNS):
        return
    missing = [name for name in WAYPOINT_COLUMNS if name not in names]
    extra = [name for name in names if name not in WAYPOINT_COLUMNS]
    if all(_is_number(field) for field in fields):
        problem = "no header; the first line must name the columns"
    elif missing:
        problem = f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)}"
        problem += f"; extra {', '.join(repr(n) for n in extra)}" if extra else ""
    elif extra:
        problem = f"extra column{'s' if len(extra) > 1 else ''} {', '.join(repr(n) for n in extra)}"
    else:
        problem = f"the columns are in another order ({','.join(names)})"
    raise PathFileError(1, f"the header must be {_HEADER}: {problem}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _row(line: int, fields: list[str], factors: tuple[float, ...]) -> list[float]:
    if len(fields) != len(WAYPOINT_COLUMNS):
        values = f"{len(fields)} value{'s' if len(fields) != 1 else ''}"
        raise PathFileError(line, f"{values}, the header has {len(WAYPOINT_COLUMNS)} ({_HEADER})")
    row = []
    for name, text, factor in zip(WAYPOINT_COLUMNS, fields, factors, strict=True):
        try:
            value = float(text)
        except ValueError:
            raise PathFileError(line, f"{name} {text.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise PathFileError(line, f"{name} {text.strip()!r} is not a finite number")
        row.append(value * factor)
    return row


def read_waypoints_csv(text: str, *, units: str = DEFAULT_UNITS, sample_time: float = 1e-3) -> list[list[float]]:
    """The rows [t, x, y, z, roll, pitch, yaw] [s, m, m, m, rad, rad, rad] of a path file's `text`.

    `units`: the file's lengths and angles ("m,rad", "mm,deg", …); `sample_time` [s]: the job's
    control period, of which the last time must be a whole number. Raises `PathFileError`.
    """
    length, angle = parse_units(units)
    factors = (1.0, length, length, length, angle, angle, angle)
    rows: list[list[float]] = []
    lines: list[int] = []
    header_seen = False
    for line, fields in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not fields or all(not field.strip() for field in fields):
            continue
        if not header_seen:
            if line != 1:
                raise PathFileError(line, f"the header {_HEADER} must be the first line")
            _header(fields)
            header_seen = True
            continue
        if len(rows) == MAX_WAYPOINTS:
            raise PathFileError(line, f"more than {MAX_WAYPOINTS:,} waypoints (the most a path may have)")
        row = _row(line, fields, factors)
        if not rows and row[0] != 0.0:
            raise PathFileError(line, f"the first waypoint's time must be 0 s, got {fields[0].strip()}")
        if rows and not row[0] > rows[-1][0]:
            raise PathFileError(
                line, f"t = {fields[0].strip()} s does not come after line {lines[-1]}'s t = {rows[-1][0]!r} s"
            )
        rows.append(row)
        lines.append(line)
    if not header_seen:
        raise PathFileError(None, f"the file is empty; it needs the header {_HEADER} and at least 2 waypoints")
    if len(rows) < 2:
        raise PathFileError(None, f"{len(rows)} waypoint{'s' if len(rows) != 1 else ''}; a path needs at least 2")
    last = rows[-1][0]
    samples = round(last / sample_time)
    if abs(samples * sample_time - last) > _WHOLE_SAMPLES_RTOL * last:
        raise PathFileError(
            lines[-1],
            f"the last time {last!r} s (the path's length) is not a whole number of samples of {sample_time!r} s",
        )
    return rows
