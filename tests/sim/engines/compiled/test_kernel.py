"""The generated kernel's passes one at a time: a stage against the numpy dynamics, a sample's cost
terms against `sim.cost`, and the vectorisation of the stage pass."""

import re

import numba
import numpy as np
import pytest

import sim
from sim import cost
from sim.engines import compiled
from sim.engines.compiled import _kernel
from tests.helpers.plant import random_poses


def _set_parameters(block, robots):
    """Lane j gets the parameters of robots[j % len(robots)], as _block copies them in."""
    for j in range(_kernel.LANES):
        parameters = compiled.robot_parameters(robots[j % len(robots)], 1e-3)
        block[_kernel.W_P : _kernel.W_P + _kernel.N_PARAMETERS, j] = parameters


def test_one_stage_matches_the_numpy_dynamics(rng):
    """_trig, _prepare and _finish on a block of random states give forward_dynamics and the IK,
    each lane with its own robot: a block may mix scenarios."""
    loaded = sim.Robot.default().replace(
        b=3.0, m_p=80.0, platform_inertia=((12.0, 0.5, -0.3), (0.5, 14.0, 0.2), (-0.3, 0.2, 25.0))
    )
    other = sim.Robot.default().replace(b=40.0, m_p=140.0, a_u=0.65, h=(1.4, 1.3, 1.33, 0.85, 0.75, 0.31))
    robots = (loaded, other)
    lanes = _kernel.LANES
    X = random_poses(rng, lanes)
    Xd = rng.normal(0.0, 0.3, (lanes, 6))
    tau = rng.normal(0.0, 500.0, (lanes, 6))
    ws = np.zeros(_kernel.WS_SIZE)
    block = ws.reshape(_kernel.WS_ROWS, lanes)  # a view: row q holds quantity q of every lane
    _set_parameters(block, robots)
    block[_kernel.W_XS : _kernel.W_XS + 6] = X.T
    block[_kernel.W_VS : _kernel.W_VS + 6] = Xd.T
    block[_kernel.W_TAU : _kernel.W_TAU + 6] = tau.T
    _kernel._trig(ws)
    _kernel._prepare(ws)
    _kernel._finish(ws)
    got = block[_kernel.W_ACC : _kernel.W_ACC + 6].T
    psi = np.arctan2(block[_kernel.W_SPS : _kernel.W_SPS + 6], block[_kernel.W_CPS : _kernel.W_CPS + 6]).T
    for r, robot in enumerate(robots):
        lane = slice(r, None, len(robots))
        expected = sim.forward_dynamics(robot, X[lane], Xd[lane], tau[lane])
        np.testing.assert_allclose(got[lane], expected, rtol=1e-11, atol=1e-11 * np.abs(expected).max())
        np.testing.assert_allclose(psi[lane], sim.inverse_kinematics(robot, X[lane]), rtol=0.0, atol=1e-13)
    assert not np.allclose(got[0::2], sim.forward_dynamics(other, X[0::2], Xd[0::2], tau[0::2]))


def _rows(block, first):
    return block[first : first + 6]


def test_a_sample_adds_the_cost_terms_of_sim_cost(rng):
    """_sample's Eq. 12 and e_MS terms are sim.cost.sample_cost and sample_joint_sq_deg, bit for bit, and it
    counts a clipped command as sim.cost.sample_saturated does."""
    lanes = _kernel.LANES
    ws = np.zeros(_kernel.WS_SIZE)
    block = ws.reshape(_kernel.WS_ROWS, lanes)  # a view: row q holds quantity q of every lane
    _set_parameters(block, (sim.Robot.default(),))
    psi_ref = rng.uniform(-2.0, 2.0, (1, 6))  # K = 1 sample
    X_ref = random_poses(rng, 1)
    X = random_poses(rng, lanes)
    angle = psi_ref + rng.normal(0.0, 0.1, (lanes, 6))  # the legs' ψ at X, as the stage pass left them
    _rows(block, _kernel.W_X)[:] = X.T
    _rows(block, _kernel.W_CPS)[:] = np.cos(angle).T
    _rows(block, _kernel.W_SPS)[:] = np.sin(angle).T
    _rows(block, _kernel.W_PSI)[:] = np.arctan2(np.sin(angle), np.cos(angle)).T  # ψ(k-1)
    _rows(block, _kernel.W_MARGIN)[:] = 1.0
    _rows(block, _kernel.W_RHO2)[:] = 1.0
    block[_kernel.W_ALIVE] = 1.0
    # the observer's estimate starts at ê = ê' = 0, so it commands 0 whatever the gains: τ is the feedforward
    feedforward = np.array([[0.0, 1999.0, -2001.0, 2000.0, 2500.0, -30.0]])
    _rows(block, _kernel.W_G0)[:] = 1e5
    lane_feedforward = np.where(np.arange(lanes)[:, None] % 2 == 0, feedforward, 0.5 * feedforward)
    tracks = np.zeros((lanes, 1, _kernel.N_TRACKS, 6))  # one scenario per lane, K = 1
    tracks[:, 0, _kernel.X_REF] = X_ref
    tracks[:, 0, _kernel.PSI_REF] = psi_ref
    tracks[:, 0, _kernel.MODEL_BASED_FEEDFORWARD] = lane_feedforward
    unused = np.empty((1, 1, 6))
    scenarios = np.arange(lanes, dtype=np.int64)
    history = np.empty(6 * lanes)  # a delay line of depth 1: no delay
    alive, died = _kernel._sample(
        ws, 0, 0, lanes, scenarios, _kernel.MODEL_BASED, 1e-3, np.zeros(49), tracks, history, False, *(unused,) * 4
    )
    assert (alive, died) == (lanes, 0)
    joint_error = psi_ref - _rows(block, _kernel.W_PSI).T  # the kernel stores the ψ(k) it used
    assert np.array_equal(block[_kernel.W_COST], cost.sample_cost(joint_error, X_ref - X))
    assert np.array_equal(block[_kernel.W_JSQ], cost.sample_joint_sq_deg(joint_error))
    assert np.all(block[_kernel.W_COST] > 0.0)
    saturated = cost.sample_saturated(lane_feedforward, 2000.0)
    assert saturated.tolist() == [True, False] * (lanes // 2)
    np.testing.assert_array_equal(block[_kernel.W_SAT], saturated.astype(float))
    np.testing.assert_array_equal(_rows(block, _kernel.W_TAU).T, np.clip(lane_feedforward, -2000.0, 2000.0))


@pytest.mark.slow
def test_the_stage_pass_is_vectorised():
    """_prepare compiles to packed double arithmetic only (no scalar mulsd/addsd, no FMA contraction)."""
    fresh = numba.njit(error_model="numpy")(_kernel._prepare.py_func)  # uncached, so the asm is inspectable
    fresh(np.zeros(_kernel.WS_SIZE))
    asm = fresh.inspect_asm(fresh.signatures[0])
    packed = re.findall(r"\bv?mulpd\b", asm)
    scalar = re.findall(r"\bv?mulsd\b", asm)
    assert len(packed) > 300 and not scalar
    assert not re.search(r"\bvfn?m(add|sub)\w*", asm)  # no contraction: numpy does not fuse either
