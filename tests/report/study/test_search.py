"""The operating-point search's rule on its own (`report.study.search`): a σ is confirmed with the
operating point's GA seeds added one at a time, rejected at the first seed whose runs diverge, and
the search falls back to its next best σ; a new search σ starts from its neighbour's widened box."""

import math

from report.study import Study
from report.study.conditions import Tuned
from report.study.jobs import samples
from report.study.plan import Condition
from report.study.records import Evaluation
from report.study.search import SEARCH_VARIANTS, _confirmed, _nearest_boxes


class _Run:
    """What `_confirmed` needs of the study's runner; GA seed `seed` of `variant` at σ diverges
    where (σ, variant, seed) is in `diverging`."""

    def __init__(self, study: Study, diverging: set):
        self.study, self.diverging = study, diverging
        self.tuned: dict[Condition, Tuned] = {}
        self.evaluations: list = []
        self.tuned_seeds: dict[float, int] = {}
        self.evaluated: list[tuple] = []

    def tune(self, wanted, what, *, starts=None):
        out = {}
        for c, n in wanted:
            out[c] = Tuned(condition=c, jobs=list(range(1, n + 1)), boxes=[starts[c]] if c in (starts or {}) else [])
            self.tuned_seeds[c.noise_std] = max(self.tuned_seeds.get(c.noise_std, 0), n)
        self.tuned.update(out)
        return out

    def evaluate_tuned(self, tuned, *, what, seeds):
        c = tuned.condition
        self.evaluated.extend((c.noise_std, c.variant, seed) for seed in tuned.jobs)
        runs = [[None if (c.noise_std, c.variant, seed) in self.diverging else 1.0] * len(seeds) for seed in tuned.jobs]
        entry = Evaluation(
            what=what,
            part=c.part,
            variant=c.variant,
            condition=c,
            jobs=[str(seed) for seed in tuned.jobs],
            path=c.path,
            noise_std=c.noise_std,
            seeds=seeds,
            duration=None,
            changes={},
            e_ms=runs,
            diverged_at=runs,
            torque_rms=runs,
        )
        self.evaluations.append(entry)
        return entry

    def log(self, line):
        pass


def _searched(run: _Run, sigma: float, box=None) -> None:
    for v in SEARCH_VARIANTS:
        c = Condition(part="search", variant=v, path="spiral", noise_std=sigma)
        run.tuned[c] = Tuned(condition=c, jobs=[1], boxes=[box] if box else [])


def _no_refinement(sigmas, what):
    raise AssertionError(f"no σ between these: {sigmas}")


def _points(*sigmas: float) -> dict:
    return {s: {"noise_std": s, "distance": d, "rejected": None} for d, s in enumerate(sigmas)}


def test_a_sigma_is_rejected_at_the_first_diverging_ga_seed_and_the_next_best_confirmed():
    study = Study()
    assert study.ga_seeds_operating == 5
    run = _Run(study, diverging={(0.06, "pid", 3)})
    for s in (0.06, 0.05):
        _searched(run, s)
    points = _points(0.06, 0.05)
    sigma = _confirmed(run, points, 0.06, list(study.search_seeds), _no_refinement)
    assert sigma == 0.05
    # 0.06 cost GA seeds 1 to 3 (3 showed it), not 5
    assert run.tuned_seeds[0.06] == 3
    assert points[0.06]["rejected"] and points[0.06]["confirm_ga_seeds"] == 3
    assert points[0.06]["confirm_diverged"]["pid"] == len(study.search_seeds)
    assert points[0.05]["confirm_ga_seeds"] == 5 and not any(points[0.05]["confirm_diverged"].values())
    # the rejected σ's conditions and evaluations leave the operating point; one evaluation per controller each
    assert {c.noise_std for c in run.tuned if c.part == "rejected"} == {0.06}
    assert {c.noise_std for c in run.tuned if c.part == "operating"} == {0.05}
    kept = [e for e in run.evaluations if e.what == "search:confirm"]
    assert sorted((e.part, e.condition.noise_std, e.jobs) for e in kept) == sorted(
        [("rejected", 0.06, ["1", "2", "3"])] * 4 + [("operating", 0.05, ["1", "2", "3", "4", "5"])] * 4
    )
    # each GA seed's gains evaluated once, though the seeds came in one at a time
    assert len(run.evaluated) == len(set(run.evaluated)) == 4 * (3 + 5)


def test_the_search_stops_where_its_fallbacks_end():
    study = Study(fallbacks=1)
    run = _Run(study, diverging={(0.06, "fic", 2), (0.05, "observer_pd", 2)})
    for s in (0.06, 0.05, 0.04):
        _searched(run, s)
    points = _points(0.06, 0.05, 0.04)
    assert _confirmed(run, points, 0.06, list(study.search_seeds), _no_refinement) == 0.05
    assert points[0.05]["rejected"] is None and points[0.05]["confirm_diverged"]["observer_pd"] > 0
    assert 0.04 not in run.tuned_seeds


def test_a_gap_below_a_rejected_sigma_is_searched_before_falling_back_across_it():
    study = Study()
    assert study.search_gap == 1.25
    run = _Run(study, diverging={(0.05, "pid", 2)})
    for s in (0.05, 0.03):
        _searched(run, s)
    points = _points(0.05, 0.03)  # distance 0 and 1
    searched = []

    def refine(sigmas, what):
        searched.extend(sigmas)
        for s in sigmas:
            _searched(run, s)
            points[s] = {"noise_std": s, "distance": 0.5, "rejected": None}

    # 0.03 is 1.67x below the rejected 0.05: 0.039 is searched, comes closer than 0.03, and is confirmed
    assert _confirmed(run, points, 0.05, list(study.search_seeds), refine) == 0.039
    assert searched == [0.039]
    assert points[0.039]["confirm_ga_seeds"] == 5 and points[0.03].get("confirm_ga_seeds") is None


def test_a_new_search_sigma_starts_from_its_nearest_neighbours_box():
    run = _Run(Study(), diverging=set())
    wide = {"K_P": [3.0, 6.5]}
    _searched(run, 0.05, box=wide)
    _searched(run, 0.1)
    new = [
        (Condition(part="search", variant=v, path="spiral", noise_std=s), 1) for s in (0.06, 0.084) for v in ("pid",)
    ]
    starts = _nearest_boxes(run, new)
    # 0.06 is nearer 0.05 (widened there), 0.084 nearer 0.1 (default box there: none to inherit)
    assert starts == {new[0][0]: wide}
    assert math.log(0.084 / 0.05) > math.log(0.1 / 0.084)


def test_jobs_are_handed_over_longest_first_by_the_path_they_simulate():
    study = Study()
    spiral = study.spec(Condition(part="map", variant="pid", path="spiral", noise_std=1e-2), ga_seed=1)
    random = study.spec(Condition(part="random", variant="pid", path="random", noise_std=1e-2), ga_seed=1)
    # the spiral's 2 s on three noise seeds, the random path's 10 s on one
    assert samples(spiral) == 2.0 * 3
    assert samples(random) == 10.0 * 1
