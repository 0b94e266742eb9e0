"""sim.margins.population: the bound a tuning constraint checks never says a disk margin is met that
loop_margins reports missed, over many random gain sets of every controller, with the shared and the
per-joint gains, a lag and a delay, on an undamped and a damped plant; its grid is loop_margins'
grid; its forms are loop_margins' forms; its kernels (sim.margins.bound_kernels) are its numpy forms."""

import numba
import numpy as np
import pytest

import sim
from sim.margins import bound_kernels, bound_stability, loop_margins, population, shared
from sim.margins.frequency import grid, sweep
from sim.margins.loop import Loop, controller_forms
from sim.margins.population import GRID, MET, REFINED, TIE, UNSTABLE, PopulationMargins
from sim.margins.stability import spectral_radius
from sim.names import CONTROLLERS
from tests.helpers.plant import STABLE

THRESHOLDS = (0.2, 0.4, 0.6645, 0.8284)  # 6 dB is α 0.6645, 45° is α 0.8284


def _scenario(controller, **keywords):
    return sim.Scenario(controller=controller, duration=0.6, **keywords)


def _gain_sets(controller, count, seed, per_joint=False):
    """(count, p, 6) gain sets about the stable ones, each gain × 10^U(-1.5, 0.5): stable and unstable ones."""
    rng = np.random.default_rng(seed)
    base = np.array(list(STABLE[controller].values()))
    shape = (count, base.size, 6) if per_joint else (count, base.size, 1)
    return np.broadcast_to(base[None, :, None] * 10.0 ** rng.uniform(-1.5, 0.5, shape), (count, base.size, 6)).copy()


def _reported(scenario, sets):
    """loop_margins' disk margin of each gain set, 0 for an unstable loop."""
    found = loop_margins(None, scenario, scenario.controller, sets)
    return np.array([m["disk_margin"] if m["stable"] else 0.0 for m in found]), found


def _never_met_when_missed(scenario, sets):
    check = PopulationMargins(scenario)
    reported, _ = _reported(scenario, sets)
    # the thresholds, and each reported margin itself and just above it: the tightest tests
    tight = np.concatenate([reported[reported > 0], reported[reported > 0] * (1.0 + 1e-12)])
    for required in (*THRESHOLDS, *tight):
        bound = check.bound(sets, float(required))
        met = bound.alpha >= required
        assert not np.any(met & (reported < required)), required
        # and a met bound is a lower bound of the reported margin within TIE, from a stable loop
        assert np.all(bound.alpha[met] <= reported[met])
        assert np.all(bound.alpha[met] >= reported[met] * (1.0 - 2 * TIE))
        assert np.all(bound.stage[met] == MET)
        assert np.all(bound.spectral_radius[met] < 1.0)
    return check, reported


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_the_bound_never_says_met_where_the_reported_margin_misses(controller):
    sets = _gain_sets(controller, 16, seed=CONTROLLERS.index(controller))
    _, reported = _never_met_when_missed(_scenario(controller), sets)
    assert np.any(reported > 0.2) and np.any(reported == 0.0)  # the draw holds both kinds


def test_with_a_lag_a_delay_and_per_joint_gains():
    robot = sim.Robot(actuator_time_constant=0.002)
    scenario = _scenario("pid", robot=robot, delay_samples=1)
    _never_met_when_missed(scenario, _gain_sets("pid", 10, seed=7, per_joint=True))
    _never_met_when_missed(scenario, _gain_sets("pid", 10, seed=8))


@pytest.mark.parametrize("robot", [{"b": 20.0}, {"coulomb": 30.0}], ids=["viscous", "coulomb"])
def test_on_a_damped_plant(robot):
    """A damped plant has no undamped modes: the refinement's points are the 12-state push-through."""
    scenario = _scenario("model_based", robot=sim.Robot(**robot), delay_samples=1)
    check, _ = _never_met_when_missed(scenario, _gain_sets("model_based", 12, seed=12))
    assert check._modes is None


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["model_based", "observer_pd", "fic"])
def test_many_random_gain_sets_on_the_default_spiral(controller):
    scenario = sim.Scenario(controller=controller)
    _never_met_when_missed(scenario, _gain_sets(controller, 60, seed=11))


def test_each_stage_decides_what_it_says():
    scenario = _scenario("model_based")
    sets = _gain_sets("model_based", 24, seed=3)
    check = PopulationMargins(scenario)
    reported, found = _reported(scenario, sets)
    bound = check.bound(sets, 0.2)
    grid_alpha = check.grid_alpha(sets).min(axis=1)
    stable = np.array([m["stable"] for m in found])
    # stage 1 stops at the grid's value, at least the reported margin
    at_grid = bound.stage == GRID
    assert np.all(bound.alpha[at_grid] == grid_alpha[at_grid]) and np.all(grid_alpha[at_grid] < 0.2)
    assert np.all(grid_alpha[stable] >= reported[stable])
    assert np.all(bound.stage[bound.stage != GRID] >= REFINED)
    assert np.all(bound.alpha[bound.stage == UNSTABLE] == 0.0)
    assert np.all(~stable[bound.stage == UNSTABLE])
    assert set(bound.stage) >= {GRID, MET}


@pytest.mark.parametrize("controller", ["model_based", "pid", "fic"])
def test_the_grid_is_loop_margins_grid(controller):
    scenario = _scenario(controller)
    sets = _gain_sets(controller, 8, seed=5)
    check = PopulationMargins(scenario)
    assert check.diagonal  # the default robot's plant diagonalises well: the fast grid is the one tested
    loop = Loop.of(scenario, check.plant, sets)
    swept = sweep(loop, grid(scenario.sample_time), np.arange(8))
    np.testing.assert_allclose(check.grid_alpha(sets), swept.disk.min(axis=1), rtol=TIE / 100)


@pytest.mark.parametrize("controller", ["model_based", "pid", "fic", "observer_pd"])
def test_one_call_for_six_gain_sets_gives_each_its_own_form(controller):
    scenario = _scenario(controller)
    sets = _gain_sets(controller, 9, seed=2)
    check = PopulationMargins(scenario)
    forms, joint = check.forms(sets)
    assert joint is not None
    for mine, theirs in zip(forms, controller_forms(scenario, check.plant, sets), strict=True):
        assert np.array_equal(mine, theirs)  # bit for bit: loop_margins' stability is the same computation


def test_coupled_laws_and_per_joint_gains_take_the_full_forms():
    scenario = _scenario("computed_torque")
    check = PopulationMargins(scenario)
    assert check.forms(_gain_sets("computed_torque", 2, seed=1))[1] is None
    assert PopulationMargins(_scenario("pid")).forms(_gain_sets("pid", 2, seed=1, per_joint=True))[1] is None


@pytest.mark.parametrize("controller", ["model_based", "pid", "fic"])
@pytest.mark.parametrize("damping", [0.0, 20.0], ids=["undamped", "damped"])
def test_the_refinements_point_is_loop_margins_point(controller, damping):
    """S_jj of a shared layout at a point (`_point_alpha`: an undamped plant's modes, a damped one's
    push-through) is loop_margins' inversion but for rounding."""
    robot = sim.Robot(actuator_time_constant=0.002, b=damping)
    scenario = _scenario(controller, robot=robot, delay_samples=1)
    sets = _gain_sets(controller, 12, seed=4)
    check = PopulationMargins(scenario)
    assert (check._modes is None) == (damping > 0)
    forms, joint = check.forms(sets)
    assert joint is not None
    loop = check._loop(forms)
    rng = np.random.default_rng(9)
    M = 300
    gains, pose, joints = rng.integers(0, 12, M), rng.integers(0, check.plant.Phi.shape[0], M), rng.integers(0, 6, M)
    log_omega = rng.uniform(np.log(check.omega[0]), np.log(check.omega[-1]), M)
    fast = check._point_alpha(loop, gains, pose, joints, joint)(log_omega)
    slow = check._point_alpha(loop, gains, pose, joints, None)(log_omega)  # point_sensitivity: loop_margins' own
    np.testing.assert_allclose(fast, slow, rtol=1e-10)


@pytest.mark.parametrize("controller", ["model_based", "pid", "fic"])
def test_the_grid_kernel_is_the_numpy_grid(controller):
    """`bound_kernels.grid_extremes` keeps each joint's largest |S_jj - 1/2|², where it is and the largest
    elsewhere, of the numpy grid's distances (`_distance`)."""
    scenario = _scenario(controller, robot=sim.Robot(actuator_time_constant=0.002), delay_samples=2)
    sets = _gain_sets(controller, 7, seed=6)
    check = PopulationMargins(scenario)
    forms, joint = check.forms(sets)
    loop = check._loop(forms)
    rows = np.arange(sets.shape[0])
    kr, ki = np.empty((check.omega.size, rows.size)), np.empty((check.omega.size, rows.size))
    bound_kernels.loop_factors(*shared.kernel_forms(joint, rows), check._z, check._scalar, kr, ki, 2)
    first, second, where = np.empty((6, rows.size)), np.empty((6, rows.size)), np.empty((6, rows.size), dtype=np.int64)
    bound_kernels.grid_extremes(kr, ki, *check._parts, first, second, where, 2)
    distance = check._distance(loop, rows, joint).reshape(rows.size, -1, 6)  # (n, P F, 6)
    ordered = np.sort(distance, axis=1)
    np.testing.assert_allclose(first.T, ordered[:, -1], rtol=1e-12)
    np.testing.assert_allclose(second.T, ordered[:, -2], rtol=1e-12)
    picked = np.take_along_axis(distance, where.T[:, None, :], axis=1)[:, 0]
    np.testing.assert_allclose(picked, ordered[:, -1], rtol=1e-12)


@pytest.mark.parametrize("tie", [TIE, 0.05], ids=["TIE", "wide"])
def test_the_kernels_points_to_refine_are_the_numpy_grids(monkeypatch, tie):
    """The points the kernel's grid hands to the refinement are those of the numpy grid: each joint's
    maximum alone, or, where another point is within the tie's width (forced with a wide one), all
    of them, found on the numpy grid."""
    monkeypatch.setattr(population, "TIE", tie)
    scenario = _scenario("model_based")
    sets = _gain_sets("model_based", 16, seed=3)
    check = PopulationMargins(scenario)
    forms, joint = check.forms(sets)
    loop = check._loop(forms)
    rows = np.arange(sets.shape[0])
    fast, fast_ties = check._kernel_grid(loop, rows, joint, 0.2)
    slow, slow_ties = check._numpy_grid(loop, rows, joint, 0.2)
    np.testing.assert_allclose(fast, slow, rtol=1e-12)
    assert sorted(zip(*fast_ties, strict=True)) == sorted(zip(*slow_ties, strict=True))
    if tie > TIE:
        assert len(fast_ties[0]) > 6 * len(np.unique(fast_ties[0]))  # near ties were there to find


@pytest.mark.parametrize(
    "controller, robot, delay, share",
    [
        ("model_based", {}, 0, 0.9),  # the default job's loop: the discs decide nearly every pose
        ("model_based", {"actuator_time_constant": 0.002}, 2, 0.0),
        ("pid", {"b": 20.0}, 1, 0.5),
        ("fic", {"coulomb": 30.0}, 0, 0.5),
    ],
)
def test_the_discs_bound_the_spectral_radius_from_above(controller, robot, delay, share):
    """Gershgorin's discs in the plant's modes (`bound_stability`) never put the spectral radius below the
    eigenvalues' (they bound it from above), never prove an unstable pose stable, and prove most of a
    stable population's poses stable where the coupling is weak (a delay's and a lag's loops are
    closer to the unit circle: fewer): the eigenvalues are left for the rest."""
    scenario = _scenario(controller, robot=sim.Robot(**robot), delay_samples=delay)
    sets = _gain_sets(controller, 24, seed=21)
    check = PopulationMargins(scenario)
    forms, joint = check.forms(sets)
    loop = check._loop(forms)
    rows = np.arange(sets.shape[0])
    rows_, torque = bound_stability.mode_rows(*shared.kernel_forms(joint, rows), loop.lag, loop.delay)
    discs = bound_stability.certificates(*check._modal, rows_, torque)
    exact = spectral_radius(loop)  # (N, P)
    assert np.all(discs >= exact * (1.0 - 1e-12))
    proved = discs < 1.0 - bound_stability.MARGIN
    assert np.all(exact[proved] < 1.0)
    stable = exact < 0.999
    assert stable.sum() >= 5 and proved[stable].mean() >= share, proved[stable].mean()
    # and the bound's stage 3 answers what the eigenvalues answer, per gain set
    np.testing.assert_array_equal(check._radius(loop, rows, joint) < 1.0, exact.max(axis=1) < 1.0)


@pytest.mark.parametrize("lag, delay", [(0.0, 0), (0.002, 2)], ids=["plain", "lag-delay"])
def test_the_modes_blocks_are_the_closed_loop_in_the_inertias_eigenvectors(lag, delay):
    """`modal_plant` and `mode_rows` give `Loop.closed`'s matrix in the inertia's eigenvectors, each mode's
    states together: its blocks B_m on the diagonal, the coupling only in the plant's rows."""
    scenario = _scenario("pid", robot=sim.Robot(actuator_time_constant=lag, b=5.0), delay_samples=delay)
    sets = _gain_sets("pid", 3, seed=5)
    check = PopulationMargins(scenario)
    forms, joint = check.forms(sets)
    loop = check._loop(forms)
    Phi4, Gamma3 = check._modal
    rows, torque = bound_stability.mode_rows(*shared.kernel_forms(joint, np.arange(3)), loop.lag, loop.delay)
    n, s = rows.shape[:2]
    P = Phi4.shape[0]
    built = np.zeros((n, P, 6, s, 6, s))
    for m in range(6):
        built[:, :, m, 2:, m, :] = rows[:, None, 2:, :]
    built[:, :, :, 0:2, :, 0:2] += Phi4[None]
    built[:, :, :, 0:2, :, :] += Gamma3[None, :, :, :, :, None] * torque[:, None, None, None, None, :]
    _, W = np.linalg.eigh(check.plant.M)
    T = np.zeros((P, 12, 12))
    T[:, :6, :6] = T[:, 6:, 6:] = W
    plant = check.plant._replace(
        Phi=np.swapaxes(T, 1, 2) @ check.plant.Phi @ T, Gamma=np.swapaxes(T, 1, 2) @ check.plant.Gamma @ W
    )
    closed = Loop(plant, forms, lag=loop.lag, delay=loop.delay).closed()
    order = np.argsort(np.arange(6 * s) % 6, kind="stable")
    np.testing.assert_allclose(built.reshape(n, P, 6 * s, 6 * s), closed[..., order][..., order, :], atol=1e-12)


def _eigenvectors(B):
    """`bound_stability._eigenvectors` of a real matrix B (s, s): (converged, X, X⁻¹)."""
    s = B.shape[0]
    H = np.array(B, dtype=complex)
    Q, Y, Z, X, Xi = (np.empty((s, s), dtype=complex) for _ in range(5))
    scratch = (np.empty(s), np.empty(s, dtype=complex), np.empty(s), np.empty(s, dtype=complex))
    ok = bound_stability._eigenvectors(H, Q, Y, Z, X, Xi, *scratch, s)
    return ok, X, Xi


@pytest.mark.parametrize("s", [2, 3, 4, 5, 7])
def test_the_blocks_eigenvectors_diagonalise_them(s):
    """The discs' compiled eigenvectors (a Schur form's, `bound_stability._eigenvectors`): unit columns, an
    inverse that is one, X⁻¹ B X diagonal with numpy's eigenvalues on it, for random real matrices (real
    and complex eigenvalues) and for blocks of the default job's loop (eigenvalues clustered near 1)."""
    rng = np.random.default_rng(s)
    matrices = [rng.normal(size=(s, s)) for _ in range(40)]
    if s == 4:
        check = PopulationMargins(_scenario("model_based"))
        sets = _gain_sets("model_based", 4, seed=3)
        rows, torque = bound_stability.mode_rows(*shared.kernel_forms(check.forms(sets)[1], np.arange(4)), 0.0, 0)
        Phi, Gamma = check._modal
        for i, p, m in [(0, 0, 0), (1, 5, 2), (2, 3, 5), (3, 1, 4)]:
            block = rows[i].copy()
            block[0:2] = Gamma[p, m, :, m, None] * torque[i]
            block[0:2, 0:2] += Phi[p, m, :, m, :]
            matrices.append(block)
    for B in matrices:
        ok, X, Xi = _eigenvectors(B)
        assert ok
        np.testing.assert_allclose(np.linalg.norm(X, axis=0), 1.0, rtol=1e-12)
        cond = np.linalg.cond(X)
        np.testing.assert_allclose(Xi @ X, np.eye(s), atol=1e-13 * cond)
        D = Xi @ B @ X
        scale = np.linalg.norm(B) * cond
        np.testing.assert_allclose(D - np.diag(np.diag(D)), 0.0, atol=1e-12 * scale)
        gaps = np.abs(np.diag(D)[:, None] - np.linalg.eigvals(B)[None, :])  # found against numpy's
        assert gaps.min(axis=0).max() <= 1e-10 * scale and gaps.min(axis=1).max() <= 1e-10 * scale


def test_a_defective_block_gets_no_disc():
    """A Jordan block has one eigenvector: its inverse's entries pass `INVERSE_LIMIT`, so that the discs
    refuse it; λ I and 0 are already diagonal."""
    ok, X, Xi = _eigenvectors(np.array([[0.9, 1.0], [0.0, 0.9]]))
    assert ok and np.abs(Xi).max() > bound_stability.INVERSE_LIMIT
    for B in (0.5 * np.eye(3), np.zeros((4, 4))):
        ok, X, Xi = _eigenvectors(B)
        assert ok
        np.testing.assert_allclose(np.abs(X), np.eye(B.shape[0]), atol=1e-15)


@pytest.mark.parametrize("robot", [{}, {"coulomb": 30.0}], ids=["undamped", "damped"])
def test_the_bound_is_the_same_bits_on_one_thread_and_on_more(robot):
    """The grid's and the discs' kernels cut the gain sets, or the (gain set, pose) pairs, into one span
    per thread: which thread computes one changes none of its operations (threshold 0: every stage
    runs for every gain set; 23 sets: spans of unequal length)."""
    scenario = _scenario("model_based", robot=sim.Robot(**robot), delay_samples=1)
    sets = _gain_sets("model_based", 23, seed=9)
    check = PopulationMargins(scenario)
    before = numba.get_num_threads()
    found = []
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            found.append(check.bound(sets, 0.0))
    finally:
        numba.set_num_threads(before)
    for other in found[1:]:
        assert all(a.tobytes() == b.tobytes() for a, b in zip(found[0], other, strict=True))


def test_the_setups_diagonalisation_is_numpys_matrix_by_matrix():
    """`shared.diagonalised` runs numpy's eig, inv and cond on two halves of the poses: the same numbers."""
    check = PopulationMargins(_scenario("model_based"))
    values, vectors = np.linalg.eig(check._response)
    inverse = np.linalg.inv(vectors)
    found = shared.diagonalised(check._response)
    for a, b in zip(found[:3], (values, vectors, inverse), strict=True):
        assert a.tobytes() == b.tobytes()
    assert found[3] == bool(np.all(np.linalg.cond(vectors) <= shared.COND_MAX))
