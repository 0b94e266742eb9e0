"""How the CLI tells jobs apart and what it says of them: `list`'s columns, `submit --robot`,
the torque's saturation in `result` and `watch`, a cancelled or failed job's best gains so far,
and the ETA of `watch`."""

from __future__ import annotations

import json
import tomllib

import pytest

from app.cli.watch import RowEta, eta_text
from tests.helpers.fake_service import job_resource

HEIGHTS = [1.39, 1.287, 1.335, 0.848, 0.742, 0.303]


def _error_line(result) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return lines[0]


# ---------------------------------------------------------------- list
def test_list_tells_the_fic_form_the_objective_and_a_custom_robot_apart(fake, run_cli, tiny_run):
    spec = tiny_run[0]
    incremental = dict(spec, controller="fic", scenario=dict(spec["scenario"], fic_form="incremental"))
    pareto = dict(spec, objective={"kind": "pareto"}, algorithm={"name": "nsga2"})
    robot = dict(spec, scenario=dict(spec["scenario"], robot={"tau_max": 1500.0}))
    weighted = dict(spec, objective={"kind": "weighted", "torque_weight": 0.01}, constraints={"torque_rms_max": 400.0})
    for job_id, variant in enumerate([incremental, pareto, robot, weighted], start=1):
        fake.add(job_resource(job_id, variant, status="queued"))
    lines = run_cli("list").stdout.splitlines()
    table = [line.strip("│┃").split("│" if line.startswith("│") else "┃") for line in lines]
    header, *rows = [[cell.strip() for cell in cells] for cells in table if len(cells) > 5]
    columns = [dict(zip(header, row, strict=True)) for row in rows]
    shown = {int(row["id"]): (row["controller"], row["objective"], row["robot"]) for row in columns}
    assert shown == {
        1: ("fic (incremental)", "eq12", "default"),
        2: ("model_based", "pareto", "default"),
        3: ("model_based", "eq12", "custom"),
        4: ("model_based", "weighted 0.01 + constraints", "default"),
    }
    assert "fic (incremental) on the spiral" in run_cli("status", "1").stdout
    assert "custom robot" in run_cli("status", "3").stdout


# ---------------------------------------------------------------- submit --robot
@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("robot.toml", f"[robot]\ntau_max = 1500.0\nb = 20\nh = {HEIGHTS}\n"),
        ("robot.toml", f"tau_max = 1500.0\nb = 20\nh = {HEIGHTS}\n"),  # Robot.load reads top-level fields too
        ("robot.json", json.dumps({"robot": {"tau_max": 1500.0, "b": 20, "h": HEIGHTS}})),
        ("robot.json", json.dumps({"tau_max": 1500.0, "b": 20, "h": HEIGHTS})),
    ],
)
def test_submit_robot_sends_the_files_fields_as_the_scenarios_robot(fake, run_cli, tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"scenario": {"robot": {"m_p": 50.0}, "noise_std": 0.0}}))
    assert run_cli("submit", "--spec", str(spec), "--robot", str(path), "-q").exit_code == 0
    body = json.loads(fake.requests[-1].content)
    assert body == {"scenario": {"robot": {"tau_max": 1500.0, "b": 20, "h": HEIGHTS}, "noise_std": 0.0}}


def test_a_robot_file_the_spec_cannot_carry_is_one_line(fake, run_cli, tmp_path):
    infinite = tmp_path / "inf.toml"
    infinite.write_text("tau_max = inf\n")
    assert "tau_max must be finite, got inf" in _error_line(run_cli("submit", "--robot", str(infinite)))
    broken = tmp_path / "broken.toml"
    broken.write_text("tau_max = \n")
    assert "the robot file" in _error_line(run_cli("submit", "--robot", str(broken)))
    assert "cannot read the robot file" in _error_line(run_cli("submit", "--robot", str(tmp_path / "none.toml")))
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    assert "holds no field" in _error_line(run_cli("submit", "--robot", str(empty)))
    assert not fake.requests


# ---------------------------------------------------------------- saturation
def test_result_and_watch_flag_a_saturated_torque(fake, run_cli, tiny_run):
    spec, history, result = tiny_run
    at_limit = [j + 1 for j, peak in enumerate(result["torque_peak"]) if peak == 2000.0]
    assert at_limit and len(at_limit) < 6  # the tiny job saturates some joints: what is checked below
    joints = ", ".join(map(str, at_limit))
    fake.add(job_resource(1, spec, history=history, result=result), history)
    shown = run_cli("result", "1").stdout
    share = f"{100 * result['saturation']:.3g} %"
    assert f"torque SATURATED: peak 2000 N·m = τ_max on joints {joints}, {share} of samples clipped" in shown
    watched = run_cli("watch", "1")
    assert f"torque SATURATED: peak 2000 N·m = τ_max on joints {joints}" in watched.stdout

    everywhere = dict(result, torque_peak=[2000.0] * 6)
    fake.add(job_resource(2, spec, history=history, result=everywhere), history)
    assert "peak 2000 N·m = τ_max on all joints" in run_cli("result", "2").stdout

    # a robot of a higher limit: the same peaks do not saturate it
    strong = dict(spec, scenario=dict(spec["scenario"], robot={"tau_max": 5000.0}))
    fake.add(job_resource(3, strong, history=history, result=dict(result, saturation=0.0)), history)
    shown = run_cli("result", "3").stdout
    assert "SATURATED" not in shown and "below τ_max 5000 N·m" in shown
    assert "SATURATED" not in run_cli("watch", "3").stdout


# ---------------------------------------------------------------- a cancelled or failed job
def test_result_of_a_cancelled_job_shows_and_exports_its_best_so_far(fake, run_cli, tiny_run, tmp_path):
    spec, history, _ = tiny_run
    spec = dict(spec, ga=dict(spec["ga"], generations=60))
    fake.add(job_resource(1, spec, status="cancelled", history=history[:1]), history[:1])
    shown = run_cli("result", "1")
    assert shown.exit_code == 0, shown.output
    assert shown.stdout.startswith("job 1 cancelled at generation 1 of 60: the best gains found so far")
    assert f"best J {history[0]['best_cost']:.10g}" in shown.stdout and "K_P" in shown.stdout
    assert "watch" not in shown.output
    assert json.loads(run_cli("result", "1", "--json").stdout) == history[0]

    path = tmp_path / "so-far.toml"
    exported = run_cli("result", "1", "--toml", str(path))
    assert exported.exit_code == 0 and "cancelled at generation 1 of 60" in exported.stderr
    document = tomllib.loads(path.read_text())
    assert document["gains"] == history[0]["best_gains"] and document["cost"] == history[0]["best_cost"]
    assert (document["status"], document["generation"], document["generations"]) == ("cancelled", 1, 60)
    assert document["scenario"]["duration"] == spec["scenario"]["duration"] and "spec_hash" not in document


def test_a_failed_or_unstarted_job_is_not_told_to_watch(fake, run_cli, tiny_run):
    spec, history, _ = tiny_run
    fake.add(job_resource(1, spec, status="failed", history=history[:1], error="ValueError: boom"), history[:1])
    shown = run_cli("result", "1").stdout
    assert shown.startswith("job 1 failed at generation 1 of 2 (ValueError: boom): the best gains found so far")
    fake.add(job_resource(2, spec, status="cancelled"))
    line = _error_line(run_cli("result", "2"))
    assert line == "error: job 2 cancelled before its first generation: it has no gains to show"
    watched = run_cli("watch", "1")
    assert watched.exit_code == 1
    assert watched.stderr.strip().splitlines()[-1] == (
        "error: job 1 failed at generation 1 of 2: ValueError: boom "
        "(hexarot-tune result 1 shows the best gains it found)"
    )


# ---------------------------------------------------------------- ETA
def _rows(startup: float, per_generation: float, generations: int) -> list[dict]:
    return [{"generation": g, "elapsed_s": startup + per_generation * (g - 1)} for g in range(1, generations + 1)]


def test_the_eta_leaves_out_the_first_generations_start_up():
    rows = _rows(startup=0.55, per_generation=0.07, generations=20)  # today's 10 s where 1.3 s remain
    eta = RowEta(20)
    assert eta(rows[0]) is None  # generation 1 is mostly start-up: no rate yet
    assert eta(rows[1]) == pytest.approx(0.07 * 18)
    assert eta(rows[9]) == pytest.approx(0.07 * 10)
    assert eta(rows[-1]) == 0.0
    joined = RowEta(20)  # a watch that joins at generation 5 spreads the start-up, then drops it
    assert joined(rows[4]) == pytest.approx(rows[4]["elapsed_s"] / 5 * 15)
    assert joined(rows[5]) == pytest.approx(0.07 * 14)


def test_eta_text():
    assert [eta_text(s) for s in (None, 0.0, 0.3, 1.26, 200, 3900)] == [
        "?",
        "0 s",
        "< 1 s",
        "1 s",
        "3 min 20 s",
        "1 h 05 min",
    ]


def test_watch_prints_an_eta_near_the_time_left(fake, run_cli, tiny_run):
    spec, history, result = tiny_run
    spec = dict(spec, ga=dict(spec["ga"], generations=20))
    rows = [dict(history[-1], generation=g, elapsed_s=0.55 + 0.07 * (g - 1)) for g in range(1, 21)]
    fake.add(job_resource(1, spec, history=rows, result=result), rows)
    fake.jobs[1].update(status="running", progress=job_resource(1, spec)["progress"])
    stream = fake._events

    def events(job_id):
        fake.jobs[1].update(job_resource(1, spec, history=rows, result=result))
        return stream(job_id)

    fake._events = events
    lines = run_cli("watch", "1").stderr.splitlines()
    assert lines[1].startswith("job 1: generation 1/20") and lines[1].endswith("ETA ?")
    assert lines[2].startswith("job 1: generation 2/20") and lines[2].endswith("ETA 1 s")  # 18 × 0.07 s
