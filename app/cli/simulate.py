"""`hexarot-tune simulate GAINS.toml`: a gains file run again, in this process, on what it was tuned
for or on a path, robot and noise of one's choice.

The file is what `result --toml` writes (`app.cli.export`): the gains and the job spec's tables of
what they were tuned for (scenario, objective, constraints, robust set, validation seeds). From
them `simulation_spec` rebuilds the job's spec (a format-1 file, with only its `[scenario]`, gets
the defaults of the rest), changed by the command's flags; `run_file` simulates the gains on its
tuning scenarios and validation seeds exactly as `workers.reevaluate` does (one batched call, the
job's aggregate, objective and constraints), so that an exported file run again with no flag gives
the job's cost, effort and validation cost (to rounding; bit for bit on the machine that ran the
job), and reports each scenario's figures too. numpy and the plant are loaded only here.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, NamedTuple

import typer

from sim.names import TRAJECTORIES

from . import options
from .check import REPRODUCE_RTOL, relative_difference
from .errors import CommandError, LocalError, SpecInputError
from .export import TUNED_FOR
from .options import print_json, reports_errors
from .plain import choice, choices_metavar

__all__ = ["read_gains_file", "simulation_spec", "Simulated", "run_file", "COMPARED", "simulate"]

COMPARED = (("cost", "J"), ("effort", "E"), ("validation_cost", "validation J"))
"""The file's figures that a run of it with no flag reproduces: (key, label)."""


def read_gains_file(path: Path) -> dict:
    """The TOML (or JSON) document of a gains file, with its `[gains]` table checked to be there."""
    from .spec_input import read_spec_file

    document = read_spec_file(path, what="gains file")
    gains = document.get("gains")
    if not isinstance(gains, dict) or not gains:
        raise SpecInputError(
            f"the gains file {path} has no [gains] table (hexarot-tune result JOB --toml FILE writes one)"
        )
    return document


def simulation_spec(
    document: Mapping[str, Any],
    *,
    trajectory: str | None = None,
    robot: Mapping[str, Any] | None = None,
    noise_std: float | None = None,
    seed: int | None = None,
) -> dict:
    """The job spec (JSON fields) a gains file's `document` was tuned for, changed by the flags:
    `trajectory` (the path's kind; the file's path parameters and its set's paths are dropped), `robot`
    (the plant's overrides, replacing the file's), `noise_std` [rad], `seed` (the noise seed of the
    scenario set's first scenario: a set of several noise seeds keeps their count and counts from it)."""
    spec: dict[str, Any] = {name: copy.deepcopy(document[name]) for name in TUNED_FOR if name in document}
    for name in ("spec_version", "controller", "layout"):
        if name in document:
            spec[name] = document[name]
    scenario = spec.setdefault("scenario", {})
    if trajectory is not None:
        scenario["trajectory"] = trajectory
        scenario.pop("trajectory_params", None)
        (spec.get("robust") or {}).pop("paths", None)  # the one path asked for, not the set's
    if robot is not None:
        scenario["robot"] = dict(robot)
    if noise_std is not None:
        scenario["noise_std"] = noise_std
    if seed is not None:
        scenario["seed"] = seed
        robust = spec.get("robust") or {}
        if robust.get("noise_seeds") is not None:
            robust["noise_seeds"] = list(range(seed, seed + len(robust["noise_seeds"])))
    return spec


class Simulated(NamedTuple):
    """A gains file run once: `scenarios`, each tuning scenario's figures (label, cost J, e_ms
    [deg², None if it diverged], effort E, torque_peak and torque_rms (6,) [N·m], saturation
    [share], diverged), in the order of the set; `figures`, the job's figures of the gains
    (`workers.Reevaluation`'s JSON fields: aggregated over the set, with constraints and validation
    costs); `validation_cost`, the mean J on the validation seeds (None without validation)."""

    scenarios: list[dict]
    figures: dict
    validation_cost: float | None


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def run_file(spec: Mapping[str, Any], gains: Mapping[str, Any], *, labels: list[str]) -> Simulated:
    """Simulate `gains` (name -> six per-joint SI values) on the tuning scenarios and validation seeds
    of `spec` (JSON fields), as `workers.reevaluate` does; `labels` name the scenarios (one per
    scenario of the set, else they are numbered)."""
    import numpy as np

    import sim
    from workers.errors import InvalidSpec
    from workers.tuning.metrics import Figures
    from workers.tuning.scenarios import build_scenarios, build_validation_scenarios
    from workers.tuning.validation import parse_spec

    try:
        checked = parse_spec(dict(spec))
        missing = [name for name in checked.gain_names if name not in gains]
        if missing:
            raise LocalError(
                f"the gains file lacks {', '.join(missing)}, which the {checked.controller} controller takes"
            )
        stacked = np.array([[gains[name] for name in checked.gain_names]], dtype=float)  # (1, G, 6)
        as_dict = {name: stacked[:, i, :] for i, name in enumerate(checked.gain_names)}
        scenarios = build_scenarios(checked)
        results = sim.evaluate_scenarios(scenarios, as_dict)
        validation = build_validation_scenarios(checked)
        held_out = [float(r.cost[0]) for r in sim.evaluate_scenarios(validation, as_dict)] if validation else None
    except (InvalidSpec, sim.SimError) as exc:
        raise LocalError(f"cannot simulate the gains file: {exc}") from exc
    figures = Figures(checked, scenarios)
    vector = figures.compute(stacked, results).vectors[0]
    if len(labels) != len(results):
        labels = [f"scenario {k}" for k in range(1, len(results) + 1)]
    per_scenario = [
        {
            "scenario": label,
            "cost": float(r.cost[0]),
            "e_ms": _finite(r.e_ms[0]),
            "effort": _finite(r.effort[0]),
            "torque_peak": [_finite(v) for v in r.torque_peak[0]],
            "torque_rms": [_finite(v) for v in r.torque_rms[0]],
            "saturation": _finite(r.saturation[0]),
            "diverged": bool(r.diverged[0]),
        }
        for label, r in zip(labels, results, strict=True)
    ]
    reported = {**figures.reported(vector), "validation_costs": held_out}
    # the mean as workers.reevaluate's caller (verify) takes it: numpy's, over the seeds in order
    mean = None if held_out is None else float(np.mean(held_out))
    return Simulated(scenarios=per_scenario, figures=reported, validation_cost=mean)


def _relative(stored: float | None, again: float | None) -> float:
    if stored is None or again is None:
        return 0.0 if stored is again else math.inf
    return relative_difference(stored, again)


def _scenarios_table(simulated: Simulated, title: str):
    from rich.table import Table

    from .render import cost

    table = Table(title=title, title_justify="left")
    for name in ["scenario", "J", "e_MS [deg²]", "E", "peak τ [N·m]", "rms τ [N·m]", "saturated"]:
        table.add_column(name, justify="left" if name == "scenario" else "right")

    def worst(values) -> str:
        finite = [v for v in values if v is not None]
        return f"{max(finite):.4g}" if len(finite) == len(values) else "–"

    def share(value) -> str:
        return "–" if value is None else f"{100 * value:.3g} %"

    rows = [(s["scenario"], s) for s in simulated.scenarios]
    if len(rows) > 1:
        rows.append(("all (as the job aggregates)", simulated.figures))
    for label, figures in rows:
        table.add_row(
            label,
            cost(figures["cost"]),
            cost(figures.get("e_ms")),
            cost(figures.get("effort")),
            worst(figures["torque_peak"]),
            worst(figures["torque_rms"]),
            share(figures.get("saturation")),
        )
    return table


@reports_errors
def simulate(
    gains_file: Annotated[Path, typer.Argument(metavar="GAINS.toml", help="A gains file of `result --toml`.")],
    trajectory: Annotated[
        str | None,
        typer.Option(
            metavar=choices_metavar(TRAJECTORIES), callback=choice(TRAJECTORIES), help="Run on this path instead."
        ),
    ] = None,
    robot_file: Annotated[
        Path | None,
        typer.Option("--robot", metavar="FILE", help="Run on this robot (a robot file, as submit --robot reads)."),
    ] = None,
    noise_std: Annotated[float | None, typer.Option(help="[rad] sensor noise on the joint angles instead.")] = None,
    seed: Annotated[
        int | None, typer.Option(help="Seed of the sensor noise instead (of the set's first scenario).")
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", metavar="DIR", help="Write tracking.png and torque.png (against time) there.", show_default=False
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON, at full precision.")] = False,
) -> None:
    """Simulate a gains file on its scenarios, or on others.

    J, e_MS, effort, torques and saturation per scenario, and the job's figures of the gains.

    Runs in this process. The file of `result --toml` holds the gains and what they were tuned for
    (the scenario, the robust set, constraints, objective, validation seeds, robot overrides); with
    no flag the gains run on exactly that, and their J, effort E and validation J are compared with
    the file's (exit status 1 if one differs by more than 1e-9). --trajectory, --robot, --noise-std
    and --seed change the scenarios (the robust set's payloads and frictions still apply).
    """
    from .render import cost, scenario_labels

    document = read_gains_file(gains_file)
    robot = None
    if robot_file is not None:
        from .robot_input import read_robot_file

        robot = read_robot_file(robot_file)
    changed = any(value is not None for value in (trajectory, robot, noise_std, seed))
    spec = simulation_spec(document, trajectory=trajectory, robot=robot, noise_std=noise_std, seed=seed)
    simulated = run_file(spec, document["gains"], labels=scenario_labels(spec))
    compared = [] if changed else [(key, label, document.get(key)) for key, label in COMPARED if key in document]
    again = {**simulated.figures, "validation_cost": simulated.validation_cost}
    differences = [
        (label, stored, again.get(key), _relative(stored, again.get(key))) for key, label, stored in compared
    ]
    failed = [label for label, *_, difference in differences if difference > REPRODUCE_RTOL]
    if plot is not None:
        _plot(plot, spec, document, gains_file)
    if as_json:
        print_json(
            {
                "file": str(gains_file),
                "spec": spec,
                "scenarios": simulated.scenarios,
                "figures": simulated.figures,
                "validation_cost": simulated.validation_cost,
                "compared": [
                    {"figure": label, "file": stored, "simulated": value, "relative_difference": _json_number(d)}
                    for label, stored, value, d in differences
                ],
            }
        )
    else:
        console = options.stdout()
        what = "the scenarios given" if changed else "what it was tuned for"
        job = f" (job {document['job']}" + (f", point {document['point']}" if "point" in document else "") + ")"
        console.print(
            f"{gains_file}{job if 'job' in document else ''}: {spec.get('controller', 'model_based')} gains on {what}"
        )
        console.print(_scenarios_table(simulated, f"{len(simulated.scenarios)} scenario(s)"))
        figures = simulated.figures
        line = f"J {cost(figures['cost'], digits=10)}   E {cost(figures.get('effort'), digits=10)}"
        if simulated.validation_cost is not None:
            seeds = len(figures["validation_costs"])
            line += f"   validation J {cost(simulated.validation_cost, digits=10)} (mean over {seeds} seeds)"
        violation = figures.get("constraint_violation") or {}
        if violation:
            line += "   " + ("feasible" if figures["feasible"] else "NOT feasible")
        console.print(line)
        for label, stored, value, difference in differences:
            console.print(f"  {label}: file {stored!r}, simulated {value!r}, relative difference {difference:.3g}")
        if compared:
            verdict = "NOT reproduced: " + ", ".join(failed) if failed else "reproduces the file's figures"
            console.print(f"  {verdict} (tolerance {REPRODUCE_RTOL:g})")
        if plot is not None:
            typer.echo(f"wrote {plot / 'tracking.png'} and {plot / 'torque.png'}", err=True)
    if failed:
        raise typer.Exit(1)


def _json_number(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _plot(folder: Path, spec: Mapping[str, Any], document: Mapping[str, Any], gains_file: Path) -> None:
    from .local import simulate as simulate_one
    from .plots import save_simulation
    from .robot_input import tau_max

    result = simulate_one(spec, document["gains"], series=True)
    scenario = spec.get("scenario") or {}
    title = f"{gains_file.name}: {spec.get('controller', 'model_based')} on the {scenario.get('trajectory', 'spiral')}"
    try:
        save_simulation(
            folder,
            series=result.series._asdict() if hasattr(result.series, "_asdict") else vars(result.series),
            tau_max=tau_max(spec),
            title=title,
        )
    except OSError as exc:
        raise CommandError(f"cannot write the plots to {folder}: {exc.strerror or exc}") from exc
