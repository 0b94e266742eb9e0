"""The figures of `hexarot-tune plot`: convergence (the paper's Fig. 3, with the validation cost
beside the tuning cost), a pareto job's front (J against E, its knee marked: `app.cli.front`) and
the best gains' tracking.

Built on matplotlib's object API with the Agg canvas (no pyplot, no display, no global state),
so plotting works on a headless server and in tests. Arrays follow `sim`'s convention: time
series (T, 6) per joint, SI inside; the figures show joint errors in degrees and the end
effector's position error in millimetres. matplotlib, slow to import, is imported where a figure
is drawn, so `tracking_errors` alone does not load it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Tracking", "tracking_errors", "report_figure", "save_report", "save_simulation"]


@dataclasses.dataclass(frozen=True)
class Tracking:
    """Tracking errors of one gain set: t (T,) [s]; joint_deg (T, 6) ψ_ref - ψ [deg];
    position_mm (T,) |p_ref - p| of the platform centroid [mm]. NaN after a divergence."""

    t: np.ndarray
    joint_deg: np.ndarray
    position_mm: np.ndarray


def _one_individual(values: Any, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim == 3:  # (T, N, 6) as sim.Series holds it: the first (only) individual
        array = array[:, 0, :]
    if array.ndim != 2 or array.shape[1] != 6:
        raise ValueError(f"series {name!r} must have shape (T, 6) or (T, N, 6), got {array.shape}")
    return array


def tracking_errors(series: Mapping[str, Any]) -> Tracking:
    """`Tracking` from a time series with t (T,), X and X_ref (poses), psi and psi_ref (joint angles).

    Takes `sim.Series` fields or the JSON of `POST /evaluate?series=true`, per joint (T, 6) or
    for a batch (T, N, 6), of which the first individual is used.
    """
    get = series.__getitem__
    t = np.asarray(get("t"), dtype=float)
    X, X_ref = _one_individual(get("X"), "X"), _one_individual(get("X_ref"), "X_ref")
    psi, psi_ref = _one_individual(get("psi"), "psi"), _one_individual(get("psi_ref"), "psi_ref")
    joint_deg = np.degrees(psi_ref - psi)
    position_mm = 1e3 * np.linalg.norm(X_ref[:, :3] - X[:, :3], axis=1)
    return Tracking(t=t, joint_deg=joint_deg, position_mm=position_mm)


def _convergence(ax, history: Sequence[Mapping[str, Any]]) -> None:
    from matplotlib.ticker import MaxNLocator

    generations = [row["generation"] for row in history]
    best = [row["best_cost"] for row in history]
    mean = [np.nan if row.get("mean_cost") is None else row["mean_cost"] for row in history]
    ax.plot(generations, best, "o-", color="tab:blue", markersize=3, label="best J")
    ax.plot(generations, mean, "s--", color="tab:orange", markersize=3, label="mean J (stable individuals)")
    if any(row.get("validation_cost") is not None for row in history):
        held_out = [np.nan if row.get("validation_cost") is None else row["validation_cost"] for row in history]
        ax.plot(generations, held_out, "^-", color="tab:purple", markersize=3, label="best's J on the validation seeds")
    ax.set_yscale("log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("generation")
    ax.set_ylabel("cost J (Eq. 12)")
    ax.set_title("Convergence of the optimiser (cf. Fig. 3)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right")


def _front(ax, points: Sequence[Mapping[str, Any]]) -> None:
    from .front import knee_index

    cost = [p["cost"] for p in points]
    effort = [p["effort"] for p in points]
    ax.plot(cost, effort, "o-", color="tab:blue", markersize=4, label="non-dominated front")
    knee = knee_index(points)
    ax.plot(cost[knee], effort[knee], "*", color="tab:red", markersize=14, label=f"knee (point {knee + 1})")
    ax.set_xscale("log")
    ax.set_xlabel("cost J (Eq. 12)")
    ax.set_ylabel("effort E (mean squared torque / τ_ref²)")
    ax.set_title("Pareto front: the knee is the point nearest the utopia point in normalised J and E")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right")


def _joint_errors(ax, tracking: Tracking) -> None:
    for joint in range(6):
        ax.plot(tracking.t, tracking.joint_deg[:, joint], linewidth=0.8, label=f"joint {joint + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ψ_ref − ψ [deg]")
    ax.set_title("Joint tracking errors of the best gains")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=3, fontsize="small")


def _position_error(ax, tracking: Tracking) -> None:
    ax.plot(tracking.t, tracking.position_mm, color="tab:green", linewidth=0.9)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|p_ref − p| [mm]")
    ax.set_title("End-effector position error of the best gains")
    ax.grid(True, alpha=0.3)


def report_figure(
    *,
    history: Sequence[Mapping[str, Any]],
    tracking: Tracking | None = None,
    front: Sequence[Mapping[str, Any]] | None = None,
    title: str = "",
):
    """A `matplotlib.figure.Figure`: convergence (history rows), then, if given (and not empty),
    a pareto job's front (its points, sorted by J), then the tracking errors."""
    from matplotlib.figure import Figure

    drawers = [lambda ax: _convergence(ax, history)]
    if front:
        drawers.append(lambda ax: _front(ax, front))
    if tracking is not None:
        drawers += [lambda ax: _joint_errors(ax, tracking), lambda ax: _position_error(ax, tracking)]
    figure = Figure(figsize=(9.0, 3.4 * len(drawers)), layout="constrained")
    axes = figure.subplots(len(drawers), 1, squeeze=False)[:, 0]
    for draw, ax in zip(drawers, axes, strict=True):
        draw(ax)
    if title:
        figure.suptitle(title)
    return figure


def save_report(
    path: Path | str,
    *,
    history: Sequence[Mapping[str, Any]],
    tracking: Tracking | None = None,
    front: Sequence[Mapping[str, Any]] | None = None,
    title: str = "",
) -> Path:
    """Write `report_figure(...)` as a PNG at `path` (150 dpi); returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figure = report_figure(history=history, tracking=tracking, front=front, title=title)
    FigureCanvasAgg(figure)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=150, format="png")
    return path


def _torques(ax, t: np.ndarray, tau: np.ndarray, tau_max: float) -> None:
    for joint in range(6):
        ax.plot(t, tau[:, joint], linewidth=0.8, label=f"joint {joint + 1}")
    if np.isfinite(tau_max):
        for sign in (1.0, -1.0):
            ax.axhline(sign * tau_max, color="tab:red", linestyle="--", linewidth=0.9)
        ax.text(t[0], tau_max, " τ_max", color="tab:red", va="bottom", fontsize="small")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("applied torque τ [N·m]")
    ax.set_title("Torque of the gains (clipped at ±τ_max, dashed)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=3, fontsize="small")


def save_simulation(folder: Path | str, *, series: Mapping[str, Any], tau_max: float, title: str = "") -> list[Path]:
    """`hexarot-tune simulate --plot DIR`: `tracking.png` (joint errors [deg] and the end effector's
    position error [mm] against time) and `torque.png` (each joint's applied torque [N·m] against
    time, ±τ_max marked) in `folder`, from one run's time series (`sim.Series` fields, (T, 1, 6));
    `tau_max` [N·m] the plant's limit (inf: none). Returns the two paths."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tracking = tracking_errors(series)
    tau = _one_individual(series["tau"], "tau")
    drawings = {
        "tracking.png": [lambda ax: _joint_errors(ax, tracking), lambda ax: _position_error(ax, tracking)],
        "torque.png": [lambda ax: _torques(ax, tracking.t, tau, tau_max)],
    }
    paths = []
    for name, drawers in drawings.items():
        figure = Figure(figsize=(9.0, 3.4 * len(drawers)), layout="constrained")
        FigureCanvasAgg(figure)
        for draw, ax in zip(drawers, figure.subplots(len(drawers), 1, squeeze=False)[:, 0], strict=True):
            draw(ax)
        if title:
            figure.suptitle(title)
        figure.savefig(folder / name, dpi=150, format="png")
        paths.append(folder / name)
    return paths
