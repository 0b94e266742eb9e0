"""Every optimiser, objective, constraint set and robust mode: deterministic, resumed bit for bit at
every generation boundary, its figures reproduced by re-simulation; the listing of the optimisers."""

from __future__ import annotations

import inspect
import pickle

import numpy as np
import pytest
from pymoo.algorithms.soo.nonconvex.de import Variant
from pymoo.algorithms.soo.nonconvex.pso import PSO

import workers
from tests.helpers.jobs import loaded_by, spec_dict, without_elapsed
from workers.tuning.tuner import Tuner

BASE = spec_dict(population=10, generations=4, duration=0.1, seed=5)
CASES = {
    "ga": {},
    "de": {"algorithm": {"name": "de", "variant": "DE/rand/1/exp"}},
    "cmaes": {"algorithm": {"name": "cmaes", "sigma": 0.2}},
    "pso": {"algorithm": {"name": "pso"}},
    "pareto": {"objective": {"kind": "pareto"}},
    "ga-weighted-cvar": {
        "objective": {"kind": "weighted", "torque_weight": 0.01},
        "robust": {"noise_seed_count": 2, "payload_scale": [1.0, 1.3], "aggregate": "cvar", "cvar_alpha": 0.5},
    },
    "de-constrained": {"algorithm": {"name": "de"}, "constraints": {"torque_rms_max": 900, "saturation_max": 0.8}},
    "cmaes-constrained-max": {
        "algorithm": {"name": "cmaes"},
        "constraints": {"torque_peak_max": 1990},
        "robust": {"viscous_friction": [0.0, 30.0], "aggregate": "max"},
    },
    "pso-constrained": {"algorithm": {"name": "pso", "adaptive": False}, "constraints": {"torque_rms_max": 800}},
    "ga-margin-constrained": {"constraints": {"disk_gain_margin_min_db": 3.0}},
    "cmaes-margin-constrained": {"algorithm": {"name": "cmaes"}, "constraints": {"disk_phase_margin_min_deg": 30.0}},
    "pareto-constrained-robust": {
        "objective": {"kind": "pareto"},
        "constraints": {"torque_rms_max": 1000},
        "robust": {"noise_seeds": [0, 9]},
    },
}


def _spec(name):
    return workers.validate_spec({**BASE, **CASES[name]})


@pytest.fixture(scope="module")
def references():
    return {}


def _reference(references, name):
    if name not in references:
        references[name] = workers.run(_spec(name))
    return references[name]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_resuming_at_every_generation_boundary_is_bit_for_bit(references, name):
    spec = _spec(name)
    history, result = _reference(references, name)
    tuner, resumed = Tuner(spec), []
    while not tuner.done:
        resumed.append(tuner.step())
        # a fresh Tuner from the pickled checkpoint, as a new process would build it
        tuner = Tuner(spec, checkpoint=pickle.loads(pickle.dumps(tuner.checkpoint())))
    assert without_elapsed(resumed) == without_elapsed(history)
    assert tuner.result() == result
    assert Tuner(spec).front() == ([] if spec.objective.kind == "pareto" else None)  # before any generation
    assert [row.generation for row in history] == [1, 2, 3, 4]
    again, _ = workers.run(spec)
    assert without_elapsed(again) == without_elapsed(history)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_the_reported_figures_are_the_re_simulated_ones(references, name):
    spec = _spec(name)
    history, result = _reference(references, name)
    [fresh] = workers.reevaluate(spec, result.gains)
    # margins and drift are asked of reevaluate on their own (tests/workers/test_result_margins.py)
    unasked = {"validation_costs", "margins", "drift"}
    assert fresh.model_dump(exclude=unasked) == result.model_dump(include=set(type(fresh).model_fields) - unasked)
    assert fresh.margins is None and fresh.drift is None and result.drift is not None
    assert fresh.validation_costs == result.validation.costs
    assert result.validation.mean == np.mean(result.validation.costs) == history[-1].validation_cost
    assert result.validation.gap == result.validation.mean - result.cost
    assert len(result.scenario_costs) == len(workers.build_scenarios(spec))
    assert result.constraint_violation.keys() == spec.constraints.limits.keys()
    assert result.feasible == all(v == 0.0 for v in result.constraint_violation.values())
    for row in history:  # each row's best, re-simulated
        [again] = workers.reevaluate(spec, row.best_gains)
        assert (again.cost, again.objective_value) == (row.best_cost, row.objective_value)


@pytest.mark.parametrize("name", ["ga", "de", "cmaes", "pso"])
def test_single_objective_optimisers_never_lose_their_best(references, name):
    history, result = _reference(references, name)
    values = [row.objective_value for row in history]
    assert all(later <= earlier for earlier, later in zip(values, values[1:], strict=False))
    assert result.objective_value == values[-1] == result.cost  # eq12: the objective is J
    assert history[-1].evaluations == 10 * 4 or name == "ga"  # the GA drops duplicates


def test_cmaes_neither_uses_nor_disturbs_numpys_global_generator(references):
    spec = _spec("cmaes")
    np.random.seed(123)
    before = np.random.get_state()
    history, _ = workers.run(spec)
    after = np.random.get_state()
    assert np.array_equal(before[1], after[1]) and before[2] == after[2]
    np.random.seed(4)  # another global state: the same run
    assert (
        without_elapsed(workers.run(spec)[0])
        == without_elapsed(history)
        == without_elapsed(_reference(references, "cmaes")[0])
    )


def test_cmaes_runs_all_its_generations_even_when_it_has_converged():
    spec = workers.validate_spec(
        {
            **spec_dict(population=6, generations=30, duration=0.02, seed=2),
            "algorithm": {"name": "cmaes", "sigma": 1e-3},
        }
    )
    history, _ = workers.run(spec)
    assert [row.generation for row in history] == list(range(1, 31))
    assert history[-1].evaluations == 6 * 30


def test_an_unmeetable_constraint_reports_its_violation():
    spec = workers.validate_spec({**BASE, "constraints": {"torque_rms_max": 1.0, "torque_peak_max": 1e6}})
    _, result = workers.run(spec)
    assert not result.feasible
    assert result.constraint_violation["torque_rms_max"] == pytest.approx(max(result.torque_rms) - 1.0)
    assert result.constraint_violation["torque_peak_max"] == 0.0


def test_a_met_constraint_is_met_by_the_best():
    _, result = workers.run(_spec("de-constrained"))
    assert result.feasible and max(result.torque_rms) <= 900 and result.saturation <= 0.8


def test_the_algorithms_are_listed_with_pymoo_s_defaults():
    listing = {info.name: info for info in workers.algorithms()}
    assert list(listing) == ["ga", "de", "cmaes", "pso", "nsga2"]
    assert listing["nsga2"].objectives == "pareto" and listing["ga"].objectives == "single"
    for info in listing.values():
        assert info.title and info.description
        assert all(option.meaning and option.type in ("number", "boolean", "string") for option in info.options)
    de = {option.name: option for option in listing["de"].options}
    variant = inspect.signature(Variant.__init__).parameters
    assert de["F"].default == variant["F"].default and de["CR"].default == variant["CR"].default
    assert de["variant"].default == "DE/best/1/bin" and "DE/rand/2/exp" in de["variant"].choices
    pso = {option.name: option.default for option in listing["pso"].options}
    defaults = inspect.signature(PSO.__init__).parameters
    for name in ("w", "c1", "c2", "adaptive", "initial_velocity", "max_velocity_rate"):
        assert pso[name] == defaults[name].default
    assert pso["perturb_best"] == defaults["pertube_best"].default
    assert [option.name for option in listing["cmaes"].options] == ["sigma"]


def test_the_listing_loads_no_numpy_pymoo_or_sim():
    """`hexarot-tune algorithms` can list the optimisers without the numerical stack (of sim, the spec
    reads only the pure-Python `sim.names`)."""
    plant = ("sim.scenario", "sim.trajectories", "sim.simulate", "sim.engines")
    assert loaded_by("import workers; workers.algorithms()", of=("numpy", "pymoo", "cma", "sqlalchemy", *plant)) == []
