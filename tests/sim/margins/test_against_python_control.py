"""The batched margins against python-control (with slycot) on the same frequency grid, and a SISO case
with an analytic margin."""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest

import sim
from sim.margins.disk import disk_gain_db, disk_phase_deg, mu_polished, mu_upper
from sim.margins.frequency import grid, point_sensitivity, sweep
from sim.margins.linearise import FrozenPlant, hold
from sim.margins.loop import ControllerForms, Loop
from sim.margins.report import _refined_crossings, _refined_disk, prepare
from sim.margins.stability import factor_range
from tests.helpers.plant import STABLE

TS = 1e-3
CASES = [(name, scale) for name in STABLE for scale in (1.0, 0.6)]
OMEGA = grid(TS, 160)


def _one_pose(loop: Loop, pose: int) -> Loop:
    plant = loop.plant
    single = FrozenPlant(*(np.asarray(part)[[pose]] for part in plant[:-1]), plant.sample_time)
    A, B, C, D = loop.forms
    forms = ControllerForms(*(part[:, [pose]] if part.shape[1] > 1 else part for part in (A, B, C, D)))
    return Loop(single, forms, lag=loop.lag, delay=loop.delay)


def _reference_loop(loop: Loop) -> control.StateSpace:
    """L = lag · z⁻ᵈ · K · P at the one pose of `loop`, for gain set 0, as python-control systems."""
    plant = control.ss(loop.plant.Phi[0], loop.plant.Gamma[0], np.hstack([np.eye(6), np.zeros((6, 6))]), 0, dt=TS)
    A, B, C, D = (part[0, 0] for part in loop.forms)
    L = control.ss(A, B, C, D, dt=TS) * plant
    if loop.delay:
        shift = control.ss(
            np.zeros((6 * loop.delay,) * 2),
            np.zeros((6 * loop.delay, 6)),
            np.zeros((6, 6 * loop.delay)),
            np.zeros((6, 6)),
            dt=TS,
        )
        shift.A[6:, :-6] = np.eye(6 * loop.delay - 6)
        shift.B[:6] = np.eye(6)
        shift.C[:, -6:] = np.eye(6)
        L = L * shift
    if loop.lag:
        a = loop.lag
        lag = control.ss(a * np.eye(6), a * (1 - a) * np.eye(6), np.eye(6), (1 - a) * np.eye(6), dt=TS)
        L = lag * L
    return L


def _at_a_time(L: control.StateSpace, j: int) -> control.StateSpace:
    others = np.eye(6)
    others[j, j] = 0.0
    return control.feedback(L, control.ss([], [], [], others, dt=TS))[j, j]


def _loop(name, scale, **scenario):
    gains = [
        STABLE[name][g] * (scale if g in sim.controllers.REGISTRY[name].loop_gains else 1.0)
        for g in sim.names.GAINS[name]
    ]
    _, _, loop, _ = prepare(None, sim.Scenario(controller=name, **scenario), name, np.array(gains), 0.5)
    return loop


@pytest.mark.slow
@pytest.mark.parametrize(("name", "scale"), CASES)
def test_disk_margins_match_python_control_on_the_grid(name, scale):
    loop = _loop(name, scale)
    for pose in (0, 3):
        single = _one_pose(loop, pose)
        swept = sweep(single, OMEGA, np.array([0]))
        L = _reference_loop(single)
        joints = range(6) if pose == 0 else (0, 3)
        for j in joints:
            dm, dgm, dpm = control.disk_margins(_at_a_time(L, j), OMEGA)
            assert swept.disk[0, 0, j] == pytest.approx(dm, rel=1e-6)
            assert float(disk_gain_db(swept.disk[0, 0, j])) == pytest.approx(dgm, rel=1e-6)
            assert float(disk_phase_deg(swept.disk[0, 0, j])) == pytest.approx(dpm, rel=1e-6)
        multi, _, _ = control.disk_margins(L, OMEGA)
        S = point_sensitivity(single, OMEGA, np.zeros(OMEGA.size, dtype=int), np.zeros(OMEGA.size, dtype=int))
        rough = mu_upper(S - 0.5 * np.eye(6))
        ours = 1.0 / mu_polished(S[np.argsort(rough)[-3:]] - 0.5 * np.eye(6)).max()
        assert ours == pytest.approx(multi, rel=1e-6)


def test_disk_margins_with_a_lag_and_a_delay_match_python_control():
    robot = sim.Robot.default().replace(actuator_time_constant=0.002)
    loop = _loop("observer_pd", 0.5, robot=robot, delay_samples=2)
    single = _one_pose(loop, 2)
    swept = sweep(single, OMEGA, np.array([0]))
    L = _reference_loop(single)
    for j in range(6):
        dm, _, _ = control.disk_margins(_at_a_time(L, j), OMEGA)
        assert swept.disk[0, 0, j] == pytest.approx(dm, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "scale"), CASES[::2])
def test_classical_margins_match_python_control(name, scale):
    loop = _one_pose(_loop(name, scale), 1)
    swept = sweep(loop, OMEGA, np.array([0]))
    gm, pm = (refined[0] for refined in _refined_crossings(loop, OMEGA, np.array([0]), swept.gm, swept.pm))
    L = _reference_loop(loop)
    for j in (0, 2, 4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref_gm, ref_pm, *_ = control.stability_margins(
                control.frd(_at_a_time(L, j), np.geomspace(OMEGA[0], OMEGA[-1], 20000))
            )
        if np.isfinite(ref_gm):
            assert gm[j] == pytest.approx(20 * np.log10(ref_gm), rel=1e-6, abs=1e-6)
        assert pm[j] == pytest.approx(ref_pm, rel=1e-6)


def _pd_on_double_integrator(mass, kp, kd):
    """One joint's PD u = K_P e + K_D (e(k) - e(k-1))/T_s on M ψ'' = τ, six such joints apart."""
    M = mass * np.eye(6)[None]
    Phi, Gamma = hold(M, np.zeros_like(M), np.zeros_like(M), TS)
    plant = FrozenPlant(np.zeros(1), np.zeros(1, dtype=int), np.zeros((1, 6)), M, 0 * M, 0 * M, Phi, Gamma, TS)
    eye = np.eye(6)[None, None]
    forms = ControllerForms(0 * eye, eye, -kd / TS * eye, (kp + kd / TS) * eye)
    return Loop(plant, forms, lag=0.0, delay=0)


def test_a_discrete_pd_on_a_double_integrator_has_its_analytic_gain_margin():
    mass, kp, kd = 6.0, 1.5e4, 300.0
    loop = _pd_on_double_integrator(mass, kp, kd)
    # L(e^{jω}) = -c cos x / (2 sin² x) (a e^{-jx} - b e^{-3jx}), x = ω T_s / 2, c = T_s²/(2m), a = K_P + K_D/T_s,
    # b = K_D/T_s: real where b sin 3x = a sin x, i.e. sin² x = (3 - a/b)/4
    c, a, b = TS**2 / (2 * mass), kp + kd / TS, kd / TS
    x = np.arcsin(np.sqrt((3 - a / b) / 4))
    real = -c * np.cos(x) / (2 * np.sin(x) ** 2) * (a * np.cos(x) - b * (4 * np.cos(x) ** 3 - 3 * np.cos(x)))
    analytic = 1.0 / abs(real)
    swept = sweep(loop, OMEGA, np.array([0]))
    gm = _refined_crossings(loop, OMEGA, np.array([0]), swept.gm, swept.pm)[0][0]
    np.testing.assert_allclose(10 ** (gm / 20), analytic, rtol=1e-9)
    _, k_max = factor_range(loop, np.array([0]))
    assert k_max[0] == pytest.approx(analytic, rel=1e-8)
    # the disk margin, refined, against the closed form's |S - 1/2| maximised by golden section to 1e-12
    from scipy.optimize import minimize_scalar

    def minus_distance(w):
        z = np.exp(1j * w * TS)
        L = c * (z + 1) / (z - 1) ** 2 * (a - b / z)
        return -abs(1 / (1 + L) - 0.5)

    at = OMEGA[np.argmin([minus_distance(w) for w in OMEGA])]
    best = minimize_scalar(minus_distance, bracket=(at * 0.97, at, at * 1.03), tol=1e-12)
    alpha, _ = _refined_disk(loop, OMEGA, np.array([0]), swept)
    np.testing.assert_allclose(alpha[0], -1 / best.fun, rtol=1e-9)
