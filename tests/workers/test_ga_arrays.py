"""The GA on arrays (`workers.tuning.optimisers.ga_arrays`) is pymoo's GA, bit for bit: run side by
side with pymoo's own `GA` (its objects, driven by ask and tell) on problems that make every branch
happen (ties in the tournaments, duplicates, infeasible individuals, a box too small for new ones),
each generation's population, generator state, counters and best are the same."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.soo.nonconvex.ga import GA, FitnessSurvival, comp_by_cv_and_fitness
from pymoo.core.individual import calc_cv
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection

from workers.tuning.metrics import Computed
from workers.tuning.optimisers import ga_arrays
from workers.tuning.optimisers.ga import GAOptimiser, pack_population
from workers.tuning.optimisers.pymoo_driver import PymooOptimiser


class _Toy(Problem):
    """A cheap stand-in for `TuningProblem`: F a (possibly rounded) bowl, G optional constraints,
    the figure vectors [F, X, G]."""

    def __init__(self, lower, upper, *, constraints=0, rounding=None):
        super().__init__(n_var=len(lower), n_obj=1, n_ieq_constr=constraints, xl=lower, xu=upper)
        self.constraints, self.rounding = constraints, rounding

    def simulate(self, X, *, spare_infeasible=False):  # a bowl has nothing to spare
        F = np.sum((X - 0.3) ** 2, axis=1)
        if self.rounding is not None:
            F = np.round(F, self.rounding)  # many equal values: the tournaments' ties
        G = None
        if self.constraints:
            G = np.stack([X[:, 0] - 0.02 * (c + 1) for c in range(self.constraints)], axis=1)  # rarely met
            G[::7] = np.inf  # a violation without bound, as a diverged individual's
        vectors = np.column_stack([F, X] + ([] if G is None else [G]))
        return Computed(F[:, None], G, vectors)

    def _evaluate(self, X, out, *args, **kwargs):
        computed = self.simulate(X)
        out["F"] = computed.F
        if computed.G is not None:
            out["G"] = computed.G
        out["figures"] = computed.vectors


def _pymoo_ga(problem, population, crossover_prob, seed):
    algorithm = GA(
        pop_size=population,
        sampling=FloatRandomSampling(),
        selection=TournamentSelection(func_comp=comp_by_cv_and_fitness),
        crossover=SBX(prob=crossover_prob),
        mutation=PM(),
        survival=FitnessSurvival(),
        eliminate_duplicates=True,
    )
    return PymooOptimiser(algorithm, problem, seed=seed)


CASES = {
    "four variables": (dict(lower=np.zeros(4), upper=np.ones(4)), 20, 0.9),
    "ties": (dict(lower=np.zeros(3), upper=np.ones(3), rounding=1), 16, 0.9),
    "constrained": (dict(lower=np.zeros(4), upper=np.ones(4), constraints=2), 20, 0.9),
    "one variable, no crossover (duplicates)": (dict(lower=np.zeros(1), upper=np.ones(1), rounding=2), 12, 0.0),
    # one variable fixed, the other in a box of width 1e-15: only a few distinct points exist
    "a box too small for new individuals": (dict(lower=np.array([0.5, 0.0]), upper=np.array([0.5, 1e-15])), 6, 0.9),
}


def _assert_same_state(theirs, ours):
    a, b = pack_population(theirs.algorithm.pop), ours.state()["pop"]
    assert sorted(a) == sorted(b) and a["evaluated"] == b["evaluated"]
    for key in ("X", "F", "G"):
        assert a[key].dtype == b[key].dtype and np.array_equal(a[key], b[key]), key
    assert sorted(a["data"]) == sorted(b["data"])
    for key, values in a["data"].items():
        assert values.dtype == b["data"][key].dtype and np.array_equal(values, b["data"][key]), key
    assert theirs.algorithm.random_state.bit_generator.state == ours.random_state.bit_generator.state
    assert theirs.algorithm.n_iter == ours.n_iter and theirs.evaluations == ours.evaluations
    for mine, other in zip(theirs.best(), ours.best(), strict=True):
        assert np.array_equal(mine, other)


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("seed", [0, 7])
def test_each_generation_is_pymoo_s(name, seed):
    box, population, crossover_prob = CASES[name]
    theirs = _pymoo_ga(_Toy(**box), population, crossover_prob, seed)
    ours = GAOptimiser(_Toy(**box), population=population, crossover=SBX(prob=crossover_prob), mutation=PM(), seed=seed)
    for _ in range(12):
        simulated = theirs.step(), ours.step()
        if simulated[0] is None:
            assert simulated[1] is None
        else:
            assert np.array_equal(simulated[0], simulated[1])
        _assert_same_state(theirs, ours)


def test_the_cases_make_every_branch_happen(monkeypatch):
    """The side-by-side test above means something only if ties, duplicates, infeasible and
    least-infeasible optima and a generation without new individuals all occur in it."""
    seen = {"ties": 0, "duplicates": 0, "no offspring": 0, "infeasible best": 0}
    duplicates, optimum = ga_arrays._duplicates, ga_arrays.optimum

    def counting_duplicates(X, other=None):
        found = duplicates(X, other)
        seen["duplicates"] += int(found.sum())
        return found

    def counting_optimum(pop):
        row = optimum(pop)
        seen["infeasible best"] += int(pop.cv[row] > 0.0)
        return row

    class CountingChoices:
        """The generator, counting its `choice` draws (only a tournament's tie draws one)."""

        def __init__(self, generator):
            self.generator = generator

        def __getattr__(self, name):
            return getattr(self.generator, name)

        def choice(self, *args, **kwargs):
            seen["ties"] += 1
            return self.generator.choice(*args, **kwargs)

    monkeypatch.setattr(ga_arrays, "_duplicates", counting_duplicates)
    monkeypatch.setattr(ga_arrays, "optimum", counting_optimum)
    for box, population, crossover_prob in CASES.values():
        ours = GAOptimiser(
            _Toy(**box), population=population, crossover=SBX(prob=crossover_prob), mutation=PM(), seed=0
        )
        ours.random_state = CountingChoices(ours.random_state)
        for _ in range(12):
            seen["no offspring"] += ours.step() is None
    assert all(count > 0 for count in seen.values()), seen


def test_a_pymoo_state_resumes_on_arrays():
    """A GA checkpoint written when pymoo's objects ran the GA continues here as pymoo continues it."""
    box, population, crossover_prob = CASES["constrained"]
    theirs = _pymoo_ga(_Toy(**box), population, crossover_prob, 3)
    for _ in range(3):
        theirs.step()
    state = {
        "pop": pack_population(theirs.algorithm.pop),
        "n_iter": theirs.algorithm.n_iter,
        "n_eval": theirs.evaluations,
        "rng_state": theirs.algorithm.random_state.bit_generator.state,
    }
    ours = GAOptimiser(_Toy(**box), population=population, crossover=SBX(prob=crossover_prob), mutation=PM(), seed=0)
    ours.restore(state)
    for _ in range(4):
        theirs.step(), ours.step()
        _assert_same_state(theirs, ours)


@pytest.mark.parametrize("constraints", [0, 1, 3])
def test_the_violation_is_pymoo_s(constraints):
    rng = np.random.default_rng(constraints)
    G = rng.normal(size=(200, constraints)) * 10.0 ** rng.integers(-12, 12, size=(200, constraints))
    if constraints:
        G[::9, 0] = np.inf
        G[::11, -1] = -0.0
    want = np.array([calc_cv(G=row, H=np.array([])) for row in G], dtype=float).ravel()
    assert np.array_equal(ga_arrays.violation(G), want)
