"""The margin constraints of a job: in the spec (limits, out of the hash when absent), in the figures
(the bound's margins, violations in dB and degrees, an unstable loop's whole limit), and in a job:
whenever it says feasible, its result's reported margins meet the limits."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import sim
import workers
from sim.margins.disk import disk_gain_db, disk_phase_deg
from tests.helpers.jobs import spec_dict
from tests.helpers.plant import STABLE
from workers.spec.jobspec import stored_json
from workers.tuning import margin_bound
from workers.tuning.margin_bound import MarginBound, least_alpha, margin_values
from workers.tuning.margins import loop_margins
from workers.tuning.metrics import Figures
from workers.tuning.scenarios import build_scenarios
from workers.tuning.tuner import Tuner, run

GM, PM = "disk_gain_margin_min_db", "disk_phase_margin_min_deg"


@pytest.mark.parametrize(
    ("constraints", "field", "says"),
    [
        ({GM: 0}, f"constraints.{GM}", "greater than 0"),
        ({GM: 41}, f"constraints.{GM}", "less than or equal to 40"),
        ({PM: 90}, f"constraints.{PM}", "less than 90"),
        ({PM: float("nan")}, f"constraints.{PM}", "finite"),
    ],
)
def test_a_margin_limit_out_of_range_names_its_field(constraints, field, says):
    with pytest.raises(workers.InvalidSpec) as caught:
        workers.validate_spec({"constraints": constraints})
    assert any(name == field and says in message for name, message in caught.value.errors)


def test_absent_margin_limits_stay_out_of_the_stored_spec_and_its_hash():
    plain = workers.validate_spec(spec_dict())
    assert set(stored_json(plain)["constraints"]) == {"torque_peak_max", "torque_rms_max", "saturation_max"}
    limited = workers.validate_spec(spec_dict(constraints={GM: 6.0}))
    assert stored_json(limited)["constraints"][GM] == 6.0 and PM not in stored_json(limited)["constraints"]
    assert workers.spec_hash(limited) != workers.spec_hash(plain)
    with pytest.raises(workers.InvalidSpec):  # a version-1 spec has no constraints at all
        workers.validate_spec({"spec_version": 1, "constraints": {GM: 6.0}})


def test_each_limit_is_a_least_disk_margin():
    for name, limit in ((GM, 6.0), (GM, 12.0), (PM, 45.0), (PM, 30.0)):
        alpha = least_alpha(name, limit)
        assert margin_values(np.array([alpha]))[name][0] == pytest.approx(limit, rel=1e-12)
    assert least_alpha(GM, 6.0) == pytest.approx(0.6645, abs=1e-4) and least_alpha(PM, 45.0) == pytest.approx(
        2 * np.tan(np.pi / 8)
    )


def _two_scenario_figures(constraints):
    spec = workers.validate_spec(
        {
            **spec_dict(duration=0.3),
            "robust": {"noise_seed_count": 2, "payload_scale": [1.0, 1.3]},
            "constraints": constraints,
        }
    )
    return spec, Figures(spec, build_scenarios(spec))


def _results(n, diverged=None):
    diverged = np.zeros(n, dtype=bool) if diverged is None else np.asarray(diverged)
    one = SimpleNamespace(
        cost=np.ones(n),
        effort=np.ones(n),
        e_ms=np.ones(n),
        diverged=diverged,
        saturation=np.zeros(n),
        torque_peak=np.ones((n, 6)),
        torque_rms=np.ones((n, 6)),
    )
    return [one] * 4


def test_the_figures_check_the_bound_on_every_distinct_loop():
    spec, figures = _two_scenario_figures({GM: 6.0, PM: 30.0, "torque_rms_max": 100.0})
    # four scenarios, two noise seeds of two payloads: two loops (the nominal is the first payload's)
    assert len(figures.margin_bound.loops) == 2
    stable = np.array(list(STABLE["model_based"].values()))
    gains = np.stack([stable * f for f in (1.0, 0.3, 30.0)])[:, :, None] * np.ones(6)
    computed = figures.compute(gains, _results(3, diverged=[False, False, True]))
    alpha = np.array([figures.margin_bound_alpha(v) for v in computed.vectors])
    np.testing.assert_array_equal(alpha, figures.margin_bound.alpha(gains))
    for i, vector in enumerate(computed.vectors):
        violation = figures.violations(vector)
        assert violation[GM] == pytest.approx(max(0.0, 6.0 - float(disk_gain_db(alpha[i]))))
        assert violation[PM] == pytest.approx(max(0.0, 30.0 - float(disk_phase_deg(alpha[i]))))
        assert figures.feasible(vector) == (violation[GM] == violation[PM] == 0.0 and i != 2)
    G = computed.G  # the order of CONSTRAINTS: the torque's, then the margins'
    assert G.shape == (3, 3) and np.all(G[2] >= 1.0)  # a diverged individual misses every constraint
    assert np.all((G[:2, 1] <= 0) == (figures.margin_bound.alpha(gains[:2]) >= least_alpha(GM, 6.0)))


def test_each_distinct_plant_is_linearised_once(monkeypatch):
    """Scenarios on one path and one robot (the spec's own, its noise seeds) share one frozen plant: the
    four scenarios of two payloads and the nominal one are two linearisations, as they are two loops."""
    calls = []
    real = margin_bound.frozen_plant
    monkeypatch.setattr(
        margin_bound, "frozen_plant", lambda scenario, step: calls.append(scenario) or real(scenario, step)
    )
    _, figures = _two_scenario_figures({GM: 6.0})
    assert len(calls) == 2 and len(figures.margin_bound.loops) == 2
    assert calls[0].robot != calls[1].robot


def test_an_unstable_loop_misses_by_its_whole_limit():
    spec, figures = _two_scenario_figures({GM: 6.0})
    unstable = np.array([1e7, 1e2, 3e5, 1e3])[None, :, None] * np.ones((1, 4, 6))  # K_P far past k_max
    bound = figures.margin_bound
    assert bound.alpha(unstable)[0] == 0.0
    vector = figures.compute(unstable, _results(1)).vectors[0]
    assert figures.violations(vector) == {GM: 6.0} and not figures.feasible(vector)


def test_no_margin_constraint_no_bound_and_the_same_width():
    spec, figures = _two_scenario_figures({"torque_rms_max": 100.0})
    assert figures.margin_bound is None and figures.margin_bound_alpha(np.zeros(figures.width)) is None
    plain = Figures(spec, build_scenarios(spec))
    assert plain.width == figures.width


@pytest.mark.parametrize(
    ("limits", "seed", "feasible"),
    [({GM: 6.0}, 3, True), ({PM: 45.0}, 3, True), ({PM: 45.0}, 1, False), ({GM: 8.0, PM: 40.0}, 4, False)],
)
def test_a_job_that_says_feasible_has_reported_margins_that_meet_its_limits(limits, seed, feasible):
    spec = workers.validate_spec(spec_dict(population=20, generations=6, duration=0.5, seed=seed, constraints=limits))
    history, result = run(spec)
    margins = result.margins
    reported = {GM: np.inf if margins.disk_gain_margin_db is None else margins.disk_gain_margin_db}
    reported[PM] = margins.disk_phase_margin_deg
    assert result.feasible is feasible and history[-1].feasible is feasible
    assert set(result.constraint_violation) == set(limits)
    for name, limit in limits.items():
        if result.feasible:
            assert margins.stable and reported[name] >= limit
        elif result.constraint_violation[name] > 0:  # by how much it misses: at least its margins' shortfall
            assert result.constraint_violation[name] >= (limit - reported[name] if margins.stable else limit)


def test_the_bound_is_below_the_reported_margin_of_every_individual_it_passes():
    spec = workers.validate_spec(spec_dict(duration=0.3, constraints={GM: 3.0}))
    bound = MarginBound(spec, build_scenarios(spec))
    rng = np.random.default_rng(4)
    stable = np.array(list(STABLE["model_based"].values()))
    gains = (stable[None, :, None] * 10.0 ** rng.uniform(-1.5, 0.5, (24, 4, 1))) * np.ones(6)
    alpha = bound.alpha(gains)
    found = loop_margins(spec, build_scenarios(spec)[0], gains)
    reported = np.array([m.disk_margin if m.stable else 0.0 for m in found])
    passed = alpha >= bound.required
    assert np.any(passed) and np.any(~passed)
    assert np.all(reported[passed] >= alpha[passed])


def _counting_simulations(monkeypatch):
    """The individuals each engine call of the job's generations simulates (the population's lanes)."""
    counts = []
    for name in ("evaluate_scenarios", "evaluate_groups"):
        real = getattr(sim, name)

        def counted(*args, _real=real, _name=name, **keywords):
            groups = args[0] if _name == "evaluate_groups" else [(args[0], args[1])]
            counts.append(next(iter(groups[0][1].values())).shape[0])
            return _real(*args, **keywords)

        monkeypatch.setattr(sim, name, counted)
    return counts


def test_a_ga_spares_the_simulation_of_what_its_bound_proves_infeasible(monkeypatch):
    """A GA with margin constraints alone simulates the individuals whose bound meets the limits and the
    least infeasible one: the others keep NaN figures and +inf objectives, are ranked by their bound's
    violation, and none is ever the best; the history counts the simulated individuals alone."""
    spec = workers.validate_spec(spec_dict(population=20, generations=5, duration=0.5, seed=3, constraints={GM: 6.0}))
    counts = _counting_simulations(monkeypatch)
    tuner = Tuner(spec)
    rows = [tuner.step() for _ in range(spec.ga.generations)]
    figures, pop = tuner.figures, tuner.optimiser.pop
    assert figures.screens
    spared = ~figures.simulated(pop.figures)
    assert sum(counts) < tuner.optimiser.evaluations  # fewer individuals simulated than evaluated
    assert np.all(pop.cv[spared] > 0.0) and np.all(np.isinf(pop.F[spared]))
    alpha = np.array([figures.margin_bound_alpha(vector) for vector in pop.figures])
    assert np.all(alpha[spared] < least_alpha(GM, 6.0))  # the bound itself proves them infeasible
    assert figures.simulated(tuner.optimiser.best()[0])
    for row in rows:
        assert np.isfinite(row.best_cost) and (row.mean_cost is None or np.isfinite(row.mean_cost))
    # a simulated individual's figures are what it gets simulated alone
    i = int(np.flatnonzero(~spared)[-1])
    [alone] = workers.reevaluate(
        spec, {n: g.tolist() for n, g in zip(spec.gain_names, figures.gains(pop.figures[i]), strict=True)}
    )
    assert alone.cost == figures.cost(pop.figures[i])


@pytest.mark.parametrize(
    "changes",
    [
        {"constraints": {GM: 6.0, "torque_rms_max": 1500.0}},  # a torque limit needs every simulation
        {"constraints": {GM: 6.0}, "algorithm": {"name": "cmaes"}},  # not a GA
    ],
)
def test_otherwise_every_individual_is_simulated(changes):
    spec = workers.validate_spec({**spec_dict(population=12, generations=2, duration=0.3, seed=3), **changes})
    tuner = Tuner(spec)
    tuner.step()
    tuner.step()
    vectors = tuner.optimiser.best()[0][None]
    assert np.all(tuner.figures.simulated(vectors))
    if "torque_rms_max" in spec.constraints.limits:
        assert not tuner.figures.screens
