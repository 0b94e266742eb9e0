"""The controllers: their declarations, their laws one sample at a time (each the formula of docs/model.md),
the tracks a scenario computes for them, their loop gains and their linear state-space forms."""

import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sim
import sim.names
from sim import controllers
from sim.controllers import linear_form
from sim.controllers.base import Controller, Track
from sim.dynamics import bias_torque, joint_space_inertia
from sim.scenario import check_gains
from tests.helpers.plant import STABLE, per_joint

ROOT = Path(__file__).resolve().parents[2]
DT = 1e-3
# every controller and form: (controller, form)
FORMS = [(name, form) for name, definition in controllers.REGISTRY.items() for form in definition.forms or ("",)]


def _spread(rng, controller, n=3):
    """(n, 6) gains around STABLE[controller], a different value per individual and joint."""
    return {name: value * 10.0 ** rng.uniform(-0.3, 0.3, (n, 6)) for name, value in STABLE[controller].items()}


def _tracks(rng, controller, K):
    """Random tracks of the controller's shapes over K samples (an inertia matrix symmetric positive definite)."""
    out = {}
    for name, track in controllers.REGISTRY[controller].tracks.items():
        if len(track.shape) == 2:
            root = rng.normal(0.0, 2.0, (K, 6, 6))
            out[name] = root @ np.swapaxes(root, -1, -2) + 10.0 * np.eye(6)
        else:
            out[name] = rng.normal(0.0, 300.0, (K, 6))
    return out


# ----------------------------------------------------------------------------- the declarations
def test_the_registry_is_sim_names_lists():
    assert tuple(controllers.REGISTRY) == sim.CONTROLLERS
    for name, definition in controllers.REGISTRY.items():
        assert definition.name == name and definition.gain_names == sim.gain_names(name)
        assert set(definition.loop_gains) <= set(definition.gains)
        for form in definition.forms or ("",):
            assert tuple(sim.names.DEFAULT_BOXES[(name, form)]) == definition.gain_names
    assert sim.names.PAPER_CONTROLLERS == tuple(n for n, d in controllers.REGISTRY.items() if d.paper)
    assert sim.FIC_FORMS == controllers.REGISTRY["fic"].forms


def test_the_names_load_no_numpy():
    code = "import sys, sim.names; print('numpy' in sys.modules, len(sim.names.CONTROLLERS))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert done.stdout.split() == ["False", str(len(sim.CONTROLLERS))]


def test_a_declaration_that_does_not_add_up_is_refused():
    law = controllers.REGISTRY["pid"].law
    good = {
        "name": "x",
        "title": "x",
        "gains": {"K_P": "", "K_D": ""},
        "states": {"e_prev": ""},
        "law": law,
        "boxes": {"": {"K_P": (0.0, 1.0), "K_D": (0.0, 1.0)}},
        "loop_gains": ("K_P",),
    }
    assert Controller(**good).box() == {"K_P": (0.0, 1.0), "K_D": (0.0, 1.0)}
    for change, message in (
        ({"boxes": {"": {"K_P": (0.0, 1.0)}}}, "default box"),
        ({"boxes": {"": {"K_P": (1.0, 0.0), "K_D": (0.0, 1.0)}}}, "lo >= hi"),
        ({"forms": ("a", "b")}, "forms"),
        ({"loop_gains": ("S_u",)}, "loop gains"),
        ({"states": {"K_P": ""}}, "share a name"),
        ({"gains": {"lambda": ""}, "boxes": {"": {"lambda": (0.0, 1.0)}}, "loop_gains": ("lambda",)}, "identifier"),
    ):
        with pytest.raises(ValueError, match=message):
            Controller(**(good | change))
    with pytest.raises(ValueError, match="track"):
        Track((3,), "")


def test_unknown_controller_raises_instead_of_defaulting():
    with pytest.raises(sim.InvalidParameter, match="controller") as caught:
        controllers.make_controller("lqr", {"K_P": np.ones((1, 6))}, DT)
    assert caught.value.field == "controller"
    with pytest.raises(sim.InvalidParameter, match="fic_form"):
        controllers.make_controller("fic", check_gains("fic", per_joint(STABLE["fic"])), DT, fic_form="pi")


# ----------------------------------------------------------------------------- each law is its formula
def _run(controller, gains, errors, *, form="", tracks=None, u_prev=None):
    """The commands (K, N, 6) of a fresh controller fed the errors (K, N, 6); u_prev (K, N, 6) or 0."""
    law = controllers.make_controller(controller, gains, DT, fic_form=form, tracks=tracks)
    u_prev = np.zeros_like(errors) if u_prev is None else u_prev
    return np.stack([law.control(k, errors[k], u_prev[k]) for k in range(errors.shape[0])])


def test_pid_is_its_formula(rng):
    g = _spread(rng, "pid")
    e = rng.normal(0.0, 1e-3, (6, 3, 6))
    u = _run("pid", g, e)
    integral, previous = np.zeros((3, 6)), e[0]
    for k in range(6):
        integral = integral + e[k]
        expected = g["K_P"] * e[k] + g["K_I"] * (DT * integral) + g["K_D"] * ((e[k] - previous) / DT)
        np.testing.assert_array_equal(u[k], expected)
        previous = e[k]


@pytest.mark.parametrize("form", sim.FIC_FORMS)
def test_fic_is_its_formula(rng, form):
    g = _spread(rng, "fic")
    e = rng.normal(0.0, 0.05, (6, 3, 6))  # some errors beyond the scale, so the clip acts
    u_prev = rng.normal(0.0, 500.0, e.shape)
    u = _run("fic", g, e, form=form, u_prev=u_prev)
    previous = e[0]
    for k in range(6):
        E = np.clip(g["S_e"] * e[k], -1.0, 1.0)
        DE = np.clip(g["S_d"] * ((e[k] - previous) / DT), -1.0, 1.0)
        expected = g["S_u"] * sim.fuzzy.infer(E, DE) + (u_prev[k] if form == "incremental" else 0.0)
        np.testing.assert_array_equal(u[k], expected)
        previous = e[k]
    assert np.any(np.abs(g["S_e"] * e) > 1.0)


def _observer(g, e):
    """(ê, ê') before each sample, Eq. 11."""
    e_hat, rate, out = np.zeros_like(e[0]), np.zeros_like(e[0]), []
    for k in range(e.shape[0]):
        out.append((e_hat, rate))
        innovation = e[k] - e_hat
        e_hat, rate = e_hat + DT * (rate + g["L_D"] * innovation), rate + DT * (g["L_P"] * innovation)
    return out


@pytest.mark.parametrize("controller", ["observer_pd", "model_based"])
def test_observer_pd_and_model_based_are_their_formulas(rng, controller):
    """Eq. 11 and u_c; model_based adds u_ID(k), Eq. 10."""
    g = _spread(rng, controller)
    e = rng.normal(0.0, 1e-3, (6, 3, 6))
    tracks = _tracks(rng, controller, 6)
    u = _run(controller, g, e, tracks=tracks)
    for k, (e_hat, rate) in enumerate(_observer(g, e)):
        expected = g["K_P"] * e_hat + g["K_D"] * rate
        if controller == "model_based":
            expected = expected + tracks["feedforward"][k]
        np.testing.assert_array_equal(u[k], expected)


def test_computed_torque_is_its_formula(rng):
    """τ = M_q (ψ''_ref + K_D ê' + K_P ê) + n, with observer-PD's ê, ê'."""
    g = _spread(rng, "computed_torque")
    e = rng.normal(0.0, 1e-3, (6, 3, 6))
    tracks = _tracks(rng, "computed_torque", 6)
    u = _run("computed_torque", g, e, tracks=tracks)
    for k, (e_hat, rate) in enumerate(_observer(g, e)):
        acceleration = tracks["psi_dd_ref"][k] + g["K_D"] * rate + g["K_P"] * e_hat
        expected = np.einsum("ij,nj->ni", tracks["inertia"][k], acceleration) + tracks["bias"][k]
        np.testing.assert_allclose(u[k], expected, rtol=1e-12, atol=1e-9)
    assert np.all(np.abs(u[3:] - tracks["bias"][3:]) > 0.0)


def test_model_based_is_observer_pd_plus_the_feedforward(rng):
    """Eq. 10: u(k) = u_ID(k) + u_c(k), u_c the observer-PD law, sample by sample."""
    gains = check_gains("model_based", per_joint(STABLE["model_based"], n=3))
    feedforward = rng.normal(0.0, 300.0, (5, 6))
    model_based = controllers.make_controller("model_based", gains, DT, feedforward=feedforward)
    observer = controllers.make_controller("observer_pd", gains, DT)
    u_prev = np.zeros((3, 6))
    for k in range(5):
        e = rng.normal(0.0, 1e-3, (3, 6))
        assert np.array_equal(model_based.control(k, e, u_prev), observer.control(k, e, u_prev) + feedforward[k])


@pytest.mark.parametrize("controller", ["model_based", "computed_torque"])
def test_a_controller_needs_its_tracks(controller):
    gains = check_gains(controller, per_joint(STABLE[controller]))
    first = next(iter(controllers.REGISTRY[controller].tracks))
    with pytest.raises(sim.InvalidParameter, match=first):
        controllers.make_controller(controller, gains, DT)
    with pytest.raises(sim.InvalidParameter, match="must be a"):
        controllers.make_controller(controller, gains, DT, tracks={first: np.zeros((5, 5))})


def test_the_classes_run_the_same_laws(rng):
    gains = check_gains("pid", _spread(rng, "pid"))
    e = rng.normal(0.0, 1e-3, (3, 6))
    zero = np.zeros_like(e)
    assert np.array_equal(
        controllers.PID(gains, DT).control(0, e, zero),
        controllers.make_controller("pid", gains, DT).control(0, e, zero),
    )
    fic = check_gains("fic", _spread(rng, "fic"))
    incremental = controllers.make_controller("fic", fic, DT, fic_form="incremental").control(0, e, zero + 1.0)
    assert np.array_equal(controllers.FIC(fic, DT, form="incremental").control(0, e, zero + 1.0), incremental)


# ----------------------------------------------------------------------------- tracks
def test_the_feedforward_is_the_gravity_torque_or_the_inverse_dynamics(robot):
    path = sim.make_trajectory("sine").head(0.05)
    gravity = controllers.feedforward_torque(robot, "gravity", path.X, path.Xd, path.Xdd)
    full = controllers.feedforward_torque(robot, "full", path.X, path.Xd, path.Xdd)
    assert np.array_equal(gravity, sim.gravity_torque(robot, path.X))
    assert np.array_equal(full, sim.inverse_dynamics(robot, path.X, path.Xd, path.Xdd))


def test_a_scenario_prepares_the_tracks_its_controller_reads_for_the_model_robot():
    model = sim.Robot.default().replace(m_p=120.0)
    scenario = sim.Scenario(duration=0.05, feedforward="full", model_robot=model)
    path = scenario.reference
    expected = sim.inverse_dynamics(model, path.X, path.Xd, path.Xdd)
    assert np.array_equal(scenario.prepared.feedforward, expected)
    assert np.array_equal(scenario.prepared.tracks["feedforward"], expected)
    assert not scenario.prepared.feedforward.flags.writeable
    for controller in ("pid", "fic", "observer_pd"):
        assert scenario.replace(controller=controller).prepared.tracks == {}
        assert scenario.replace(controller=controller).prepared.feedforward is None
    computed = scenario.replace(controller="computed_torque").prepared.tracks
    assert set(computed) == {"inertia", "psi_dd_ref", "bias"}
    assert np.array_equal(computed["inertia"], joint_space_inertia(model, path.X))
    assert np.array_equal(computed["bias"], bias_torque(model, path.X, path.Xd))
    assert np.array_equal(computed["psi_dd_ref"], controllers.joint_accelerations(model, path.X, path.Xd, path.Xdd))
    # the three terms are the model's inverse dynamics along the reference (tests/sim/test_dynamics.py)
    tau = np.einsum("kij,kj->ki", computed["inertia"], computed["psi_dd_ref"]) + computed["bias"]
    assert np.abs(tau - expected).max() <= 1e-9 * np.abs(expected).max()
    assert all(not values.flags.writeable for values in computed.values())


def test_the_joint_accelerations_are_the_second_derivative_of_the_joint_path(robot):
    path = sim.make_trajectory("spiral").head(0.2)
    psi = path.psi(robot)
    psi_dd = controllers.joint_accelerations(robot, path.X, path.Xd, path.Xdd)
    central = (psi[2:] - 2.0 * psi[1:-1] + psi[:-2]) / DT**2
    np.testing.assert_allclose(central, psi_dd[1:-1], rtol=0.0, atol=1e-4 * np.abs(psi_dd).max())


def test_no_controller_is_special_cased_by_the_scenario_or_the_engines():
    sources = [ROOT / "sim" / "scenario.py", ROOT / "sim" / "simulate.py", ROOT / "sim" / "engines" / "numpy.py"]
    sources += [p for p in (ROOT / "sim" / "engines" / "compiled").rglob("*.py") if p.name != "_kernel.py"]
    for path in sources:
        text = path.read_text()
        for name in sim.CONTROLLERS:
            # the Scenario's default controller is the one place a name may appear
            occurrences = text.count(f'"{name}"') - (path.name == "scenario.py" and name == "model_based")
            assert occurrences == 0, (path.name, name)


# ----------------------------------------------------------------------------- loop gains
@pytest.mark.parametrize(("controller", "form"), FORMS)
def test_the_loop_gains_scale_the_feedback_command(rng, controller, form):
    """The loop gains times c scale the command's feedback part by c (its tracks' part set to 0)."""
    definition = controllers.REGISTRY[controller]
    gains = _spread(rng, controller)
    tracks = {
        name: (np.broadcast_to(np.eye(6) * 20.0, (4, 6, 6)) if len(t.shape) == 2 else np.zeros((4, 6)))
        for name, t in definition.tracks.items()
    }
    e = rng.normal(0.0, 1e-4, (4, 3, 6))
    scaled = {name: value * (3.0 if name in definition.loop_gains else 1.0) for name, value in gains.items()}
    u = _run(controller, gains, e, form=form, tracks=tracks)
    np.testing.assert_allclose(_run(controller, scaled, e, form=form, tracks=tracks), 3.0 * u, rtol=1e-12, atol=0)
    assert np.all(u[1:] != 0.0)


# ----------------------------------------------------------------------------- the linear form
@pytest.mark.parametrize(("controller", "form"), FORMS)
def test_the_linear_form_is_the_law_stepped(rng, controller, form):
    """x(k+1) = A x + B e, u = C x + D e reproduce the law from k = 1 on, for errors in its linear region."""
    definition = controllers.REGISTRY[controller]
    gains = {name: value[0] for name, value in _spread(rng, controller, n=1).items()}
    inertia = _tracks(rng, controller, 1).get("inertia")
    tracks = {"inertia": inertia[0]} if inertia is not None else {}
    K = 12
    # small enough for the FIC's linear region (|E|, |DE| ≤ 1/3) and the clip's inside
    e = rng.normal(0.0, 1e-5, (K, 1, 6))
    run_tracks = {
        name: (np.broadcast_to(inertia, (K, 6, 6)) if len(t.shape) == 2 else np.zeros((K, 6)))
        for name, t in definition.tracks.items()
    }
    law = controllers.make_controller(
        controller, {n: v[None] for n, v in gains.items()}, DT, fic_form=form, tracks=run_tracks
    )
    commands, states = [], []
    u_prev = np.zeros((1, 6))
    for k in range(K):
        commands.append(law.control(k, e[k], u_prev)[0])
        states.append(np.concatenate([law.state[name][0] for name in definition.states]))
        u_prev = commands[-1][None]
    form_ = linear_form(controller, gains, DT, form=form, tracks=tracks)
    x = states[0]
    if form_.states[-1:] == ("u_prev",):
        x = np.concatenate([x, commands[0]])
    for k in range(1, K):
        u = form_.C @ x + form_.D @ e[k, 0]
        np.testing.assert_allclose(u, commands[k], rtol=1e-9, atol=1e-12 * np.abs(commands[k]).max())
        x = form_.A @ x + form_.B @ e[k, 0]
    n = len(form_.states)
    assert form_.A.shape == (6 * n, 6 * n) and form_.B.shape == (6 * n, 6) and form_.C.shape == (6, 6 * n)


def test_the_linear_form_of_pid_per_joint():
    """PID per joint: x = (e(k-1), Σ e); u = K_P e + K_I T_s (Σ + e) + K_D (e - e(k-1)) / T_s."""
    A, B, C, D = linear_form("pid", {"K_P": 2.0, "K_I": 3.0, "K_D": 5.0}, DT).joint(4)
    np.testing.assert_allclose(A, [[0.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(B, [[1.0], [1.0]])
    np.testing.assert_allclose(C, [[-5.0 / DT, 3.0 * DT]])
    np.testing.assert_allclose(D, [[2.0 + 3.0 * DT + 5.0 / DT]])


def test_the_linear_form_of_the_fic_is_its_fuzzy_pd_at_the_origin():
    """DU = E + DE near the origin: u = S_u (S_e e + S_d (e - e(k-1)) / T_s)."""
    A, B, C, D = linear_form("fic", {"S_e": 10.0, "S_d": 0.01, "S_u": 1e4}, DT).joint(0)
    np.testing.assert_allclose(A, [[0.0]])
    np.testing.assert_allclose(B, [[1.0]])
    np.testing.assert_allclose(C, [[-1e4 * 0.01 / DT]])
    np.testing.assert_allclose(D, [[1e4 * (10.0 + 0.01 / DT)]])
    incremental = linear_form("fic", {"S_e": 10.0, "S_d": 0.01, "S_u": 1e4}, DT, form="incremental")
    assert incremental.states == ("e_prev", "u_prev")


def test_computed_torque_s_linear_form_couples_the_joints_through_the_inertia(rng):
    gains = {name: value for name, value in STABLE["computed_torque"].items()}
    M = joint_space_inertia(sim.Robot.default(), sim.HOME)
    form = linear_form("computed_torque", gains, DT, tracks={"inertia": M})
    np.testing.assert_allclose(form.C, np.hstack([gains["K_P"] * M, gains["K_D"] * M]))
    with pytest.raises(ValueError, match="coupled"):
        form.joint(0)
    diagonal = linear_form("computed_torque", gains, DT, tracks={"inertia": 2.0 * np.eye(6)})
    assert diagonal.joint(0)[2].tolist() == [[2.0 * gains["K_P"], 2.0 * gains["K_D"]]]
    with pytest.raises(sim.InvalidParameter, match="inertia"):
        linear_form("computed_torque", gains, DT)


def test_a_prepared_scenario_pickles():
    """Its tracks are a plain dict of arrays: a scenario with its prepared inputs can go to another process."""
    scenario = sim.Scenario(controller="computed_torque", duration=0.01)
    prepared = pickle.loads(pickle.dumps(scenario.prepared))
    assert all(np.array_equal(prepared.tracks[name], scenario.prepared.tracks[name]) for name in prepared.tracks)
