"""Each list of `sim.names` is exactly what the code accepts, and nothing else is accepted."""

from pathlib import Path

import numpy as np
import pytest

import sim
from sim import controllers, engines, names, trajectories
from sim.engines import compiled
from sim.scenario import check_gains
from tests.helpers.plant import PATH_PARAMS, STABLE, per_joint


def test_the_public_lists_are_the_names_module_s():
    for name in ("CONTROLLERS", "ENGINES", "FEEDFORWARD", "FIC_FORMS", "TRAJECTORIES"):
        assert getattr(sim, name) is getattr(names, name)
    assert sim.gain_names is names.gain_names


def test_trajectory_builders_are_the_trajectories():
    assert tuple(trajectories._KINDS) == names.TRAJECTORIES
    assert trajectories.TRAJECTORIES is names.TRAJECTORIES
    for kind in names.TRAJECTORIES:
        assert sim.make_trajectory(kind, **PATH_PARAMS.get(kind, {})).name == kind
        assert sim.Scenario(trajectory=kind).trajectory == kind
    with pytest.raises(sim.InvalidParameter, match="trajectory"):
        sim.make_trajectory("circle")


def test_docs_model_lists_every_trajectory_and_its_parameters():
    text = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text()
    for kind in names.TRAJECTORIES:
        parameters = ", ".join(f"`{name}`" for name in sim.make_trajectory(kind, **PATH_PARAMS.get(kind, {})).params)
        assert f"| `{kind}` | {parameters} |" in text, kind


def test_engines_are_the_engine_table():
    assert tuple(engines.MODULES) == names.ENGINES
    for engine in names.ENGINES:
        assert callable(engines.load(engine).run)
        assert sim.Scenario(engine=engine).engine == engine


def test_controllers_and_their_gains():
    assert tuple(names.GAINS) == names.CONTROLLERS == tuple(controllers.REGISTRY)
    assert names.PAPER_CONTROLLERS == ("pid", "fic", "observer_pd", "model_based")
    # the kernel has a code for each controller and form, and nothing else
    assert set(compiled._CODES) == {(name, form) for name, form in names.DEFAULT_BOXES}
    for controller in names.CONTROLLERS:
        gains = check_gains(controller, per_joint(STABLE[controller]))
        assert tuple(gains) == names.gain_names(controller) == sim.Scenario(controller=controller).gain_names
        tracks = sim.Scenario(controller=controller, duration=0.003).prepared.tracks
        assert set(tracks) == set(controllers.REGISTRY[controller].tracks)
        law = controllers.make_controller(controller, gains, 1e-3, tracks=tracks)
        assert law.control(0, np.zeros((1, 6)), np.zeros((1, 6))).shape == (1, 6)
    with pytest.raises(sim.InvalidParameter, match="controller"):
        names.gain_names("lqr")


def test_fic_forms_feedforwards_and_integrators():
    assert tuple(form for controller, form in compiled._CODES if controller == "fic") == names.FIC_FORMS
    gains = check_gains("fic", per_joint(STABLE["fic"]))
    for form in names.FIC_FORMS:
        assert sim.Scenario(controller="fic", fic_form=form).fic_form == form
        controllers.make_controller("fic", gains, 1e-3, fic_form=form)
    path = sim.make_trajectory("spiral").head(0.01)
    for kind in names.FEEDFORWARD:
        assert sim.Scenario(feedforward=kind).feedforward == kind
        u_ID = controllers.feedforward_torque(sim.Robot.default(), kind, path.X, path.Xd, path.Xdd)
        assert u_ID.shape == (10, 6)
    for integrator in names.INTEGRATORS:
        assert sim.Scenario(integrator=integrator).integrator == integrator
    with pytest.raises(sim.InvalidParameter, match="fic_form"):
        controllers.make_controller("fic", gains, 1e-3, fic_form="pi")
    with pytest.raises(sim.InvalidParameter, match="feedforward"):
        controllers.feedforward_torque(sim.Robot.default(), "none", path.X, path.Xd, path.Xdd)
