# GENERATED FILE - do not edit. Written by sim/engines/compiled/generate.py; rerun
# `python -m sim.engines.compiled.generate` after changing the generator (a test checks they agree).
"""The numba kernel of the compiled engine (generated; see sim/engines/compiled/generate.py).

Blocks of LANES = 8 lanes, a lane one individual on one scenario; a block's state is one flat
float64 workspace, quantity q of lane j at ws[q * LANES + j] (offsets W_*), the lane's scenario
parameters included. Each pass is one loop over the lanes with straight-line code, vectorised
across lanes; no value ever crosses lanes. Every pass is written out again for narrow blocks of
NARROW_LANES = 4 lanes (the functions named _4), the same operations on each lane.
"""

import math

import numpy as np
from numba import njit, prange

LANES = 8
NARROW_LANES = 4
PI = math.pi
TWO_PI = 2.0 * math.pi
RAD_TO_DEG = 180.0 / math.pi

# controller codes, one per controller and form (sim.controllers.registry)
PID = 0  # pid
FIC_POSITIONAL = 1  # fic, positional
FIC_INCREMENTAL = 2  # fic, incremental
OBSERVER_PD = 3  # observer_pd
MODEL_BASED = 4  # model_based
COMPUTED_TORQUE = 5  # computed_torque
# (controller, form or "") of each code, in code order
CONTROLLER_KEYS = (("pid", ""), ("fic", "positional"), ("fic", "incremental"), ("observer_pd", ""), ("model_based", ""), ("computed_torque", ""),)
N_GAINS = 4  # gain rows of a lane: the most gains of any controller
N_STATES = 2  # state rows of a lane: the most states of any controller

# robot parameter vector p: index, name
PARAMETERS = (
    "a_u",  # arm length [m]
    "a_u2_minus_a_l2",  # a_u² - a_l² [m²]
    "two_a_u",  # 2 a_u [m]
    "h0",  # height of arm 1's plane [m]
    "h1",  # height of arm 2's plane [m]
    "h2",  # height of arm 3's plane [m]
    "h3",  # height of arm 4's plane [m]
    "h4",  # height of arm 5's plane [m]
    "h5",  # height of arm 6's plane [m]
    "px0",  # x of spherical joint 1 in {P} [m]
    "px1",  # x of spherical joint 2 in {P} [m]
    "px2",  # x of spherical joint 3 in {P} [m]
    "px3",  # x of spherical joint 4 in {P} [m]
    "px4",  # x of spherical joint 5 in {P} [m]
    "px5",  # x of spherical joint 6 in {P} [m]
    "py0",  # y of spherical joint 1 in {P} [m] (z is 0)
    "py1",  # y of spherical joint 2 in {P} [m] (z is 0)
    "py2",  # y of spherical joint 3 in {P} [m] (z is 0)
    "py3",  # y of spherical joint 4 in {P} [m] (z is 0)
    "py4",  # y of spherical joint 5 in {P} [m] (z is 0)
    "py5",  # y of spherical joint 6 in {P} [m] (z is 0)
    "m_eff",  # platform mass plus the six link ends m_l/3 at the spherical joints [kg]
    "Ixx",  # inertia xx of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "Iyy",  # inertia yy of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "Izz",  # inertia zz of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "Ixy",  # inertia xy of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "Ixz",  # inertia xz of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "Iyz",  # inertia yz of the platform plus those point masses, about the centroid in {P} [kg·m²]
    "k_joint",  # arm inertia plus the link end m_l/3 at the universal joint, m_u a_u²/3 + J_m + m_l a_u²/3 [kg·m²]
    "k_half",  # k_joint / 2 [kg·m²]
    "coupling",  # m_l / 6, the coupling of a link's two ends [kg]
    "b",  # viscous friction [N·m·s/rad]
    "gravity_force",  # -(m_p + 3 m_l) g, the z force of gravity on the platform and the link ends [N]
    "coulomb",  # Coulomb friction τ_c [N·m] (0: none), read by the _coulomb pass
    "coulomb_velocity",  # its velocity scale v [rad/s]: the friction is τ_c tanh(ψ'/v)
    "tau_max",  # torque limit [N·m] (inf: none)
    "lag",  # exp(-T_s/T) of the actuator lag on the command (0: none)
    "encoder_resolution",  # step of the encoder the measured angle is rounded to [rad] (0: none)
    "delay_samples",  # measurement delay d [samples], as a float
)
N_PARAMETERS = 39
# the index of each parameter in p (and in the rows W_P of the workspace)
P_A_U = 0
P_A_U2_MINUS_A_L2 = 1
P_TWO_A_U = 2
P_H0 = 3
P_H1 = 4
P_H2 = 5
P_H3 = 6
P_H4 = 7
P_H5 = 8
P_PX0 = 9
P_PX1 = 10
P_PX2 = 11
P_PX3 = 12
P_PX4 = 13
P_PX5 = 14
P_PY0 = 15
P_PY1 = 16
P_PY2 = 17
P_PY3 = 18
P_PY4 = 19
P_PY5 = 20
P_M_EFF = 21
P_IXX = 22
P_IYY = 23
P_IZZ = 24
P_IXY = 25
P_IXZ = 26
P_IYZ = 27
P_K_JOINT = 28
P_K_HALF = 29
P_COUPLING = 30
P_B = 31
P_GRAVITY_FORCE = 32
P_COULOMB = 33
P_COULOMB_VELOCITY = 34
P_TAU_MAX = 35
P_LAG = 36
P_ENCODER_RESOLUTION = 37
P_DELAY_SAMPLES = 38

# per-sample inputs of a scenario, tracks[s, k, TRACK + row, :]: first row, meaning
X_REF = 0  # reference pose [m, rad]
XD_REF = 1  # reference pose rates [m/s, rad/s]
PSI_REF = 2  # reference joint angles, unwrapped [rad]
NOISE = 3  # sensor noise on the measured joint angles [rad]
# each controller's own tracks, after those (one controller runs per call: their rows overlap)
MODEL_BASED_FEEDFORWARD = 4  # 1 row: u_ID of Eq. 10 along the reference, of the model robot [N·m]
COMPUTED_TORQUE_INERTIA = 4  # 6 rows: M_q(ψ_ref), the model robot's joint-space inertia along the reference [kg·m²]
COMPUTED_TORQUE_PSI_DD_REF = 10  # 1 row: ψ''_ref, the joint accelerations of the reference [rad/s²]
COMPUTED_TORQUE_BIAS = 11  # 1 row: n(ψ_ref, ψ'_ref), the model robot's bias torques along the reference [N·m]
# the `Prepared` field each scenario track is read from, in order
TRACKS = ("X_ref", "Xd_ref", "psi_ref", "noise",)
# per controller, each of its tracks: its name in `Prepared.tracks`, first row, rows
CONTROLLER_TRACKS = {
    "pid": (),
    "fic": (),
    "observer_pd": (),
    "model_based": (("feedforward", 4, 1),),
    "computed_torque": (("inertia", 4, 6), ("psi_dd_ref", 10, 1), ("bias", 11, 1),),
}
N_TRACKS = 12  # the most track rows of any controller's call

# workspace rows (each LANES values): first row of each quantity
W_X = 0  # 6 rows: pose at the current sample [m, rad]
W_V = 6  # 6 rows: pose rates at the current sample [m/s, rad/s]
W_XS = 12  # 6 rows: pose at which the current RK4 stage is evaluated
W_VS = 18  # 6 rows: pose rates of the current RK4 stage
W_SX = 24  # 6 rows: RK4 running sum k1 + 2 k2 + 2 k3 + k4 of the pose rates
W_SV = 30  # 6 rows: RK4 running sum of the pose accelerations
W_TRIG = 36  # 6 rows: cos, sin of roll, pitch, yaw of XS
W_CPS = 42  # 6 rows: cos ψ of the legs at XS
W_SPS = 48  # 6 rows: sin ψ
W_MARGIN = 54  # 6 rows: ρ² - c² [m²]; negative: out of reach
W_RHO2 = 60  # 6 rows: ρ² [m²]
W_PSID = 66  # 6 rows: ψ' of the legs at (XS, VS) [rad/s], for the Coulomb friction
W_JV = 72  # 36 rows: twist Jacobian J_v, row i (leg) times column a (twist component)
W_T0 = 108  # 6 rows: -(b ψ' + τ_c tanh(ψ'/v) + the joint-side bias) of each leg [N·m]: the torque-like part of the rhs
W_RHS0 = 114  # 6 rows: gravity minus the platform-side bias [N, N·m]
W_CHOL = 120  # 15 rows: strictly lower Cholesky factor of the mass matrix, row-major
W_CHOLINV = 135  # 6 rows: reciprocals of the factor's diagonal
W_ACC = 141  # 6 rows: pose accelerations of the current stage
W_TAU = 147  # 6 rows: applied (clipped) torque held over the step [N·m]
W_LAG = 153  # 6 rows: the actuator lag's output y(k-1), before the clip [N·m]
W_PSI = 159  # 6 rows: true joint angles at the last sample, unwrapped [rad]
W_C0 = 165  # 6 rows: controller state 1 (in the order of its declaration's states, per joint)
W_C1 = 171  # 6 rows: controller state 2 (in the order of its declaration's states, per joint)
W_G0 = 177  # 6 rows: gain 1 of the controller (canonical order, per joint)
W_G1 = 183  # 6 rows: gain 2 of the controller (canonical order, per joint)
W_G2 = 189  # 6 rows: gain 3 of the controller (canonical order, per joint)
W_G3 = 195  # 6 rows: gain 4 of the controller (canonical order, per joint)
W_COST = 201  # 1 rows: running Σ of Eq. 12
W_JSQ = 202  # 1 rows: running Σ of squared joint errors [deg²]
W_PEAK = 203  # 6 rows: max |τ| [N·m]
W_TSQ = 209  # 6 rows: Σ τ² [N²·m²]
W_ALIVE = 215  # 1 rows: 1 while the lane's loop has not diverged, else 0
W_KDIV = 216  # 1 rows: sample of divergence (K if none), as a float
W_SAT = 217  # 1 rows: samples whose command was clipped (sim.cost.sample_saturated), as a float
W_P = 218  # 39 rows: the lane's scenario parameters, in the order of PARAMETERS
WS_ROWS = 257
WS_SIZE = WS_ROWS * LANES

@njit(cache=True, error_model="numpy")
def _clip(value, limit):
    """value clipped to [-limit, limit]; NaN stays NaN, as with numpy.clip."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@njit(cache=True, error_model="numpy")
def _nan_max(peak, value):
    """max(peak, value) that keeps a NaN once it appeared, as numpy.maximum."""
    if value > peak or value != value:
        return value
    return peak


# inlined by numba, not left to LLVM: whether LLVM inlines the FIC's six calls a sample into `_sample`
# hangs on the size of the other controllers' branches, and once cost the FIC a tenth of its speed
@njit(cache=True, error_model="numpy", inline="always")
def _fuzzy(E, DE, table):
    """sim.fuzzy.infer for one pair E, DE in [-1, 1]; table: (49,) rule outputs, row DE, column E."""
    position = (E + 1.0) * 3.0
    lower = min(max(math.floor(position), 0.0), 5.0)
    i = int(lower)
    ti = position - lower
    position = (DE + 1.0) * 3.0
    lower = min(max(math.floor(position), 0.0), 5.0)
    jj = int(lower)
    tj = position - lower
    return (1.0 - ti) * ((1.0 - tj) * table[7 * jj + i] + tj * table[7 * jj + 7 + i]) + ti * (
        (1.0 - tj) * table[7 * jj + i + 1] + tj * table[7 * jj + 8 + i]
    )

@njit(cache=True, error_model="numpy")
def _pin(ws, j, s, k, tracks):
    """Hold a diverged lane j (of scenario s) at the reference state of sample k with zero torque: its
    numbers stay finite (no NaN, inf or subnormal slows the block down) and are never reported."""
    for a in range(6):
        ws[(W_X + a) * 8 + j] = tracks[s, k, X_REF, a]
        ws[(W_XS + a) * 8 + j] = tracks[s, k, X_REF, a]
        ws[(W_V + a) * 8 + j] = tracks[s, k, XD_REF, a]
        ws[(W_VS + a) * 8 + j] = tracks[s, k, XD_REF, a]
        ws[(W_TAU + a) * 8 + j] = 0.0

@njit(cache=True, error_model="numpy")
def _trig(ws):
    """cos and sin of roll, pitch, yaw of the stage pose XS into TRIG: the only libm calls of a stage."""
    for j in range(8):
        roll = ws[120 + j]  # XS[3]
        ws[288 + j] = math.cos(roll)  # TRIG[0]
        ws[296 + j] = math.sin(roll)  # TRIG[1]
        pitch = ws[128 + j]  # XS[4]
        ws[304 + j] = math.cos(pitch)  # TRIG[2]
        ws[312 + j] = math.sin(pitch)  # TRIG[3]
        yaw = ws[136 + j]  # XS[5]
        ws[320 + j] = math.cos(yaw)  # TRIG[4]
        ws[328 + j] = math.sin(yaw)  # TRIG[5]


@njit(cache=True, error_model="numpy")
def _prepare(ws):
    """Leg kinematics, mass matrix (Cholesky factor) and bias at the stage state (XS, VS).

    Everything of M_v (O'', α) = G - h + J_vᵀ (τ - b ψ') that does not depend on τ: CPS, SPS,
    MARGIN, RHO2, JV, T0, RHS0, CHOL, CHOLINV, each lane with its own robot (rows P).
    Out-of-reach legs give NaN, never an exception.
    """
    for j in range(8):
        a_u = ws[1744 + j]  # P[0]
        a_u2_minus_a_l2 = ws[1752 + j]  # P[1]
        two_a_u = ws[1760 + j]  # P[2]
        h0 = ws[1768 + j]  # P[3]
        h1 = ws[1776 + j]  # P[4]
        h2 = ws[1784 + j]  # P[5]
        h3 = ws[1792 + j]  # P[6]
        h4 = ws[1800 + j]  # P[7]
        h5 = ws[1808 + j]  # P[8]
        px0 = ws[1816 + j]  # P[9]
        px1 = ws[1824 + j]  # P[10]
        px2 = ws[1832 + j]  # P[11]
        px3 = ws[1840 + j]  # P[12]
        px4 = ws[1848 + j]  # P[13]
        px5 = ws[1856 + j]  # P[14]
        py0 = ws[1864 + j]  # P[15]
        py1 = ws[1872 + j]  # P[16]
        py2 = ws[1880 + j]  # P[17]
        py3 = ws[1888 + j]  # P[18]
        py4 = ws[1896 + j]  # P[19]
        py5 = ws[1904 + j]  # P[20]
        m_eff = ws[1912 + j]  # P[21]
        Ixx = ws[1920 + j]  # P[22]
        Iyy = ws[1928 + j]  # P[23]
        Izz = ws[1936 + j]  # P[24]
        Ixy = ws[1944 + j]  # P[25]
        Ixz = ws[1952 + j]  # P[26]
        Iyz = ws[1960 + j]  # P[27]
        k_joint = ws[1968 + j]  # P[28]
        k_half = ws[1976 + j]  # P[29]
        coupling = ws[1984 + j]  # P[30]
        b = ws[1992 + j]  # P[31]
        gravity_force = ws[2000 + j]  # P[32]
        x = ws[96 + j]  # XS[0]
        y = ws[104 + j]  # XS[1]
        z = ws[112 + j]  # XS[2]
        vx = ws[144 + j]  # VS[0]
        vy = ws[152 + j]  # VS[1]
        vz = ws[160 + j]  # VS[2]
        roll_d = ws[168 + j]  # VS[3]
        pitch_d = ws[176 + j]  # VS[4]
        yaw_d = ws[184 + j]  # VS[5]
        cr = ws[288 + j]  # TRIG[0]
        sr = ws[296 + j]  # TRIG[1]
        cp = ws[304 + j]  # TRIG[2]
        sp = ws[312 + j]  # TRIG[3]
        cy = ws[320 + j]  # TRIG[4]
        sy = ws[328 + j]  # TRIG[5]
        # R = Rz(yaw) Ry(pitch) Rx(roll), in the operation order of sim.kinematics.rotation
        R00 = cy * cp
        R01 = cy * sp * sr - sy * cr
        R02 = cy * sp * cr + sy * sr
        R10 = sy * cp
        R11 = sy * sp * sr + cy * cr
        R12 = sy * sp * cr - cy * sr
        R20 = -sp
        R21 = cp * sr
        R22 = cp * cr
        # angular velocity ω = E θ'
        omx = cy * cp * roll_d + (-sy) * pitch_d
        omy = sy * cp * roll_d + cy * pitch_d
        omz = (-sp) * roll_d + yaw_d
        # leg 1: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_0 = R00 * px0 + R01 * py0
        ry_0 = R10 * px0 + R11 * py0
        rz_0 = R20 * px0 + R21 * py0
        dx_0 = x + rx_0
        dy_0 = y + ry_0
        dz_0 = (z + rz_0) - h0
        rho2_0 = dx_0 * dx_0 + dy_0 * dy_0
        c_0 = (rho2_0 + dz_0 * dz_0 + a_u2_minus_a_l2) / two_a_u
        margin_0 = rho2_0 - c_0 * c_0
        root_0 = math.sqrt(margin_0)
        cps_0 = (dx_0 * c_0 - dy_0 * root_0) / rho2_0
        sps_0 = (dy_0 * c_0 + dx_0 * root_0) / rho2_0
        ws[336 + j] = cps_0  # CPS[0]
        ws[384 + j] = sps_0  # SPS[0]
        ws[432 + j] = margin_0  # MARGIN[0]
        ws[480 + j] = rho2_0  # RHO2[0]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_0 = a_u * cps_0
        uhy_0 = a_u * sps_0
        wx_0 = -uhy_0
        wy_0 = uhx_0
        lx_0 = dx_0 - uhx_0
        ly_0 = dy_0 - uhy_0
        lz_0 = dz_0
        ilw_0 = 1.0 / (lx_0 * wx_0 + ly_0 * wy_0)
        # row of J_v: [l, r × l] / (l · w)
        J0_0 = lx_0 * ilw_0
        J1_0 = ly_0 * ilw_0
        J2_0 = lz_0 * ilw_0
        J3_0 = (ry_0 * lz_0 - rz_0 * ly_0) * ilw_0
        J4_0 = (rz_0 * lx_0 - rx_0 * lz_0) * ilw_0
        J5_0 = (rx_0 * ly_0 - ry_0 * lx_0) * ilw_0
        ws[576 + j] = J0_0  # JV[0]
        ws[584 + j] = J1_0  # JV[1]
        ws[592 + j] = J2_0  # JV[2]
        ws[600 + j] = J3_0  # JV[3]
        ws[608 + j] = J4_0  # JV[4]
        ws[616 + j] = J5_0  # JV[5]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_0 = k_half * J0_0 + coupling * wx_0
        Q1_0 = k_half * J1_0 + coupling * wy_0
        Q2_0 = k_half * J2_0
        Q3_0 = k_half * J3_0 - coupling * (rz_0 * wy_0)
        Q4_0 = k_half * J4_0 + coupling * (rz_0 * wx_0)
        Q5_0 = k_half * J5_0 + coupling * (rx_0 * wy_0 - ry_0 * wx_0)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_0 = omy * rz_0 - omz * ry_0
        oy_0 = omz * rx_0 - omx * rz_0
        oz_0 = omx * ry_0 - omy * rx_0
        sdx_0 = vx + ox_0
        sdy_0 = vy + oy_0
        sdz_0 = vz + oz_0
        psid_0 = (lx_0 * sdx_0 + ly_0 * sdy_0 + lz_0 * sdz_0) * ilw_0
        ws[528 + j] = psid_0  # PSID[0]
        ldx_0 = sdx_0 - wx_0 * psid_0
        ldy_0 = sdy_0 - wy_0 * psid_0
        ldz_0 = sdz_0
        ax_0 = omy * oz_0 - omz * oy_0
        ay_0 = omz * ox_0 - omx * oz_0
        az_0 = omx * oy_0 - omy * ox_0
        psid2_0 = psid_0 * psid_0
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_0 = (lx_0 * ax_0 + ly_0 * ay_0 + lz_0 * az_0 + (lx_0 * uhx_0 + ly_0 * uhy_0) * psid2_0 + (ldx_0 * ldx_0 + ldy_0 * ldy_0 + ldz_0 * ldz_0)) * ilw_0
        aux_0 = wx_0 * cc_0 - uhx_0 * psid2_0
        auy_0 = wy_0 * cc_0 - uhy_0 * psid2_0
        ws[864 + j] = -(b * psid_0) - (k_joint * cc_0 + coupling * (wx_0 * ax_0 + wy_0 * ay_0))  # T0[0]
        # leg 2: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_1 = R00 * px1 + R01 * py1
        ry_1 = R10 * px1 + R11 * py1
        rz_1 = R20 * px1 + R21 * py1
        dx_1 = x + rx_1
        dy_1 = y + ry_1
        dz_1 = (z + rz_1) - h1
        rho2_1 = dx_1 * dx_1 + dy_1 * dy_1
        c_1 = (rho2_1 + dz_1 * dz_1 + a_u2_minus_a_l2) / two_a_u
        margin_1 = rho2_1 - c_1 * c_1
        root_1 = math.sqrt(margin_1)
        cps_1 = (dx_1 * c_1 - dy_1 * root_1) / rho2_1
        sps_1 = (dy_1 * c_1 + dx_1 * root_1) / rho2_1
        ws[344 + j] = cps_1  # CPS[1]
        ws[392 + j] = sps_1  # SPS[1]
        ws[440 + j] = margin_1  # MARGIN[1]
        ws[488 + j] = rho2_1  # RHO2[1]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_1 = a_u * cps_1
        uhy_1 = a_u * sps_1
        wx_1 = -uhy_1
        wy_1 = uhx_1
        lx_1 = dx_1 - uhx_1
        ly_1 = dy_1 - uhy_1
        lz_1 = dz_1
        ilw_1 = 1.0 / (lx_1 * wx_1 + ly_1 * wy_1)
        # row of J_v: [l, r × l] / (l · w)
        J0_1 = lx_1 * ilw_1
        J1_1 = ly_1 * ilw_1
        J2_1 = lz_1 * ilw_1
        J3_1 = (ry_1 * lz_1 - rz_1 * ly_1) * ilw_1
        J4_1 = (rz_1 * lx_1 - rx_1 * lz_1) * ilw_1
        J5_1 = (rx_1 * ly_1 - ry_1 * lx_1) * ilw_1
        ws[624 + j] = J0_1  # JV[6]
        ws[632 + j] = J1_1  # JV[7]
        ws[640 + j] = J2_1  # JV[8]
        ws[648 + j] = J3_1  # JV[9]
        ws[656 + j] = J4_1  # JV[10]
        ws[664 + j] = J5_1  # JV[11]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_1 = k_half * J0_1 + coupling * wx_1
        Q1_1 = k_half * J1_1 + coupling * wy_1
        Q2_1 = k_half * J2_1
        Q3_1 = k_half * J3_1 - coupling * (rz_1 * wy_1)
        Q4_1 = k_half * J4_1 + coupling * (rz_1 * wx_1)
        Q5_1 = k_half * J5_1 + coupling * (rx_1 * wy_1 - ry_1 * wx_1)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_1 = omy * rz_1 - omz * ry_1
        oy_1 = omz * rx_1 - omx * rz_1
        oz_1 = omx * ry_1 - omy * rx_1
        sdx_1 = vx + ox_1
        sdy_1 = vy + oy_1
        sdz_1 = vz + oz_1
        psid_1 = (lx_1 * sdx_1 + ly_1 * sdy_1 + lz_1 * sdz_1) * ilw_1
        ws[536 + j] = psid_1  # PSID[1]
        ldx_1 = sdx_1 - wx_1 * psid_1
        ldy_1 = sdy_1 - wy_1 * psid_1
        ldz_1 = sdz_1
        ax_1 = omy * oz_1 - omz * oy_1
        ay_1 = omz * ox_1 - omx * oz_1
        az_1 = omx * oy_1 - omy * ox_1
        psid2_1 = psid_1 * psid_1
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_1 = (lx_1 * ax_1 + ly_1 * ay_1 + lz_1 * az_1 + (lx_1 * uhx_1 + ly_1 * uhy_1) * psid2_1 + (ldx_1 * ldx_1 + ldy_1 * ldy_1 + ldz_1 * ldz_1)) * ilw_1
        aux_1 = wx_1 * cc_1 - uhx_1 * psid2_1
        auy_1 = wy_1 * cc_1 - uhy_1 * psid2_1
        ws[872 + j] = -(b * psid_1) - (k_joint * cc_1 + coupling * (wx_1 * ax_1 + wy_1 * ay_1))  # T0[1]
        # leg 3: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_2 = R00 * px2 + R01 * py2
        ry_2 = R10 * px2 + R11 * py2
        rz_2 = R20 * px2 + R21 * py2
        dx_2 = x + rx_2
        dy_2 = y + ry_2
        dz_2 = (z + rz_2) - h2
        rho2_2 = dx_2 * dx_2 + dy_2 * dy_2
        c_2 = (rho2_2 + dz_2 * dz_2 + a_u2_minus_a_l2) / two_a_u
        margin_2 = rho2_2 - c_2 * c_2
        root_2 = math.sqrt(margin_2)
        cps_2 = (dx_2 * c_2 - dy_2 * root_2) / rho2_2
        sps_2 = (dy_2 * c_2 + dx_2 * root_2) / rho2_2
        ws[352 + j] = cps_2  # CPS[2]
        ws[400 + j] = sps_2  # SPS[2]
        ws[448 + j] = margin_2  # MARGIN[2]
        ws[496 + j] = rho2_2  # RHO2[2]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_2 = a_u * cps_2
        uhy_2 = a_u * sps_2
        wx_2 = -uhy_2
        wy_2 = uhx_2
        lx_2 = dx_2 - uhx_2
        ly_2 = dy_2 - uhy_2
        lz_2 = dz_2
        ilw_2 = 1.0 / (lx_2 * wx_2 + ly_2 * wy_2)
        # row of J_v: [l, r × l] / (l · w)
        J0_2 = lx_2 * ilw_2
        J1_2 = ly_2 * ilw_2
        J2_2 = lz_2 * ilw_2
        J3_2 = (ry_2 * lz_2 - rz_2 * ly_2) * ilw_2
        J4_2 = (rz_2 * lx_2 - rx_2 * lz_2) * ilw_2
        J5_2 = (rx_2 * ly_2 - ry_2 * lx_2) * ilw_2
        ws[672 + j] = J0_2  # JV[12]
        ws[680 + j] = J1_2  # JV[13]
        ws[688 + j] = J2_2  # JV[14]
        ws[696 + j] = J3_2  # JV[15]
        ws[704 + j] = J4_2  # JV[16]
        ws[712 + j] = J5_2  # JV[17]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_2 = k_half * J0_2 + coupling * wx_2
        Q1_2 = k_half * J1_2 + coupling * wy_2
        Q2_2 = k_half * J2_2
        Q3_2 = k_half * J3_2 - coupling * (rz_2 * wy_2)
        Q4_2 = k_half * J4_2 + coupling * (rz_2 * wx_2)
        Q5_2 = k_half * J5_2 + coupling * (rx_2 * wy_2 - ry_2 * wx_2)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_2 = omy * rz_2 - omz * ry_2
        oy_2 = omz * rx_2 - omx * rz_2
        oz_2 = omx * ry_2 - omy * rx_2
        sdx_2 = vx + ox_2
        sdy_2 = vy + oy_2
        sdz_2 = vz + oz_2
        psid_2 = (lx_2 * sdx_2 + ly_2 * sdy_2 + lz_2 * sdz_2) * ilw_2
        ws[544 + j] = psid_2  # PSID[2]
        ldx_2 = sdx_2 - wx_2 * psid_2
        ldy_2 = sdy_2 - wy_2 * psid_2
        ldz_2 = sdz_2
        ax_2 = omy * oz_2 - omz * oy_2
        ay_2 = omz * ox_2 - omx * oz_2
        az_2 = omx * oy_2 - omy * ox_2
        psid2_2 = psid_2 * psid_2
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_2 = (lx_2 * ax_2 + ly_2 * ay_2 + lz_2 * az_2 + (lx_2 * uhx_2 + ly_2 * uhy_2) * psid2_2 + (ldx_2 * ldx_2 + ldy_2 * ldy_2 + ldz_2 * ldz_2)) * ilw_2
        aux_2 = wx_2 * cc_2 - uhx_2 * psid2_2
        auy_2 = wy_2 * cc_2 - uhy_2 * psid2_2
        ws[880 + j] = -(b * psid_2) - (k_joint * cc_2 + coupling * (wx_2 * ax_2 + wy_2 * ay_2))  # T0[2]
        # leg 4: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_3 = R00 * px3 + R01 * py3
        ry_3 = R10 * px3 + R11 * py3
        rz_3 = R20 * px3 + R21 * py3
        dx_3 = x + rx_3
        dy_3 = y + ry_3
        dz_3 = (z + rz_3) - h3
        rho2_3 = dx_3 * dx_3 + dy_3 * dy_3
        c_3 = (rho2_3 + dz_3 * dz_3 + a_u2_minus_a_l2) / two_a_u
        margin_3 = rho2_3 - c_3 * c_3
        root_3 = math.sqrt(margin_3)
        cps_3 = (dx_3 * c_3 - dy_3 * root_3) / rho2_3
        sps_3 = (dy_3 * c_3 + dx_3 * root_3) / rho2_3
        ws[360 + j] = cps_3  # CPS[3]
        ws[408 + j] = sps_3  # SPS[3]
        ws[456 + j] = margin_3  # MARGIN[3]
        ws[504 + j] = rho2_3  # RHO2[3]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_3 = a_u * cps_3
        uhy_3 = a_u * sps_3
        wx_3 = -uhy_3
        wy_3 = uhx_3
        lx_3 = dx_3 - uhx_3
        ly_3 = dy_3 - uhy_3
        lz_3 = dz_3
        ilw_3 = 1.0 / (lx_3 * wx_3 + ly_3 * wy_3)
        # row of J_v: [l, r × l] / (l · w)
        J0_3 = lx_3 * ilw_3
        J1_3 = ly_3 * ilw_3
        J2_3 = lz_3 * ilw_3
        J3_3 = (ry_3 * lz_3 - rz_3 * ly_3) * ilw_3
        J4_3 = (rz_3 * lx_3 - rx_3 * lz_3) * ilw_3
        J5_3 = (rx_3 * ly_3 - ry_3 * lx_3) * ilw_3
        ws[720 + j] = J0_3  # JV[18]
        ws[728 + j] = J1_3  # JV[19]
        ws[736 + j] = J2_3  # JV[20]
        ws[744 + j] = J3_3  # JV[21]
        ws[752 + j] = J4_3  # JV[22]
        ws[760 + j] = J5_3  # JV[23]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_3 = k_half * J0_3 + coupling * wx_3
        Q1_3 = k_half * J1_3 + coupling * wy_3
        Q2_3 = k_half * J2_3
        Q3_3 = k_half * J3_3 - coupling * (rz_3 * wy_3)
        Q4_3 = k_half * J4_3 + coupling * (rz_3 * wx_3)
        Q5_3 = k_half * J5_3 + coupling * (rx_3 * wy_3 - ry_3 * wx_3)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_3 = omy * rz_3 - omz * ry_3
        oy_3 = omz * rx_3 - omx * rz_3
        oz_3 = omx * ry_3 - omy * rx_3
        sdx_3 = vx + ox_3
        sdy_3 = vy + oy_3
        sdz_3 = vz + oz_3
        psid_3 = (lx_3 * sdx_3 + ly_3 * sdy_3 + lz_3 * sdz_3) * ilw_3
        ws[552 + j] = psid_3  # PSID[3]
        ldx_3 = sdx_3 - wx_3 * psid_3
        ldy_3 = sdy_3 - wy_3 * psid_3
        ldz_3 = sdz_3
        ax_3 = omy * oz_3 - omz * oy_3
        ay_3 = omz * ox_3 - omx * oz_3
        az_3 = omx * oy_3 - omy * ox_3
        psid2_3 = psid_3 * psid_3
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_3 = (lx_3 * ax_3 + ly_3 * ay_3 + lz_3 * az_3 + (lx_3 * uhx_3 + ly_3 * uhy_3) * psid2_3 + (ldx_3 * ldx_3 + ldy_3 * ldy_3 + ldz_3 * ldz_3)) * ilw_3
        aux_3 = wx_3 * cc_3 - uhx_3 * psid2_3
        auy_3 = wy_3 * cc_3 - uhy_3 * psid2_3
        ws[888 + j] = -(b * psid_3) - (k_joint * cc_3 + coupling * (wx_3 * ax_3 + wy_3 * ay_3))  # T0[3]
        # leg 5: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_4 = R00 * px4 + R01 * py4
        ry_4 = R10 * px4 + R11 * py4
        rz_4 = R20 * px4 + R21 * py4
        dx_4 = x + rx_4
        dy_4 = y + ry_4
        dz_4 = (z + rz_4) - h4
        rho2_4 = dx_4 * dx_4 + dy_4 * dy_4
        c_4 = (rho2_4 + dz_4 * dz_4 + a_u2_minus_a_l2) / two_a_u
        margin_4 = rho2_4 - c_4 * c_4
        root_4 = math.sqrt(margin_4)
        cps_4 = (dx_4 * c_4 - dy_4 * root_4) / rho2_4
        sps_4 = (dy_4 * c_4 + dx_4 * root_4) / rho2_4
        ws[368 + j] = cps_4  # CPS[4]
        ws[416 + j] = sps_4  # SPS[4]
        ws[464 + j] = margin_4  # MARGIN[4]
        ws[512 + j] = rho2_4  # RHO2[4]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_4 = a_u * cps_4
        uhy_4 = a_u * sps_4
        wx_4 = -uhy_4
        wy_4 = uhx_4
        lx_4 = dx_4 - uhx_4
        ly_4 = dy_4 - uhy_4
        lz_4 = dz_4
        ilw_4 = 1.0 / (lx_4 * wx_4 + ly_4 * wy_4)
        # row of J_v: [l, r × l] / (l · w)
        J0_4 = lx_4 * ilw_4
        J1_4 = ly_4 * ilw_4
        J2_4 = lz_4 * ilw_4
        J3_4 = (ry_4 * lz_4 - rz_4 * ly_4) * ilw_4
        J4_4 = (rz_4 * lx_4 - rx_4 * lz_4) * ilw_4
        J5_4 = (rx_4 * ly_4 - ry_4 * lx_4) * ilw_4
        ws[768 + j] = J0_4  # JV[24]
        ws[776 + j] = J1_4  # JV[25]
        ws[784 + j] = J2_4  # JV[26]
        ws[792 + j] = J3_4  # JV[27]
        ws[800 + j] = J4_4  # JV[28]
        ws[808 + j] = J5_4  # JV[29]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_4 = k_half * J0_4 + coupling * wx_4
        Q1_4 = k_half * J1_4 + coupling * wy_4
        Q2_4 = k_half * J2_4
        Q3_4 = k_half * J3_4 - coupling * (rz_4 * wy_4)
        Q4_4 = k_half * J4_4 + coupling * (rz_4 * wx_4)
        Q5_4 = k_half * J5_4 + coupling * (rx_4 * wy_4 - ry_4 * wx_4)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_4 = omy * rz_4 - omz * ry_4
        oy_4 = omz * rx_4 - omx * rz_4
        oz_4 = omx * ry_4 - omy * rx_4
        sdx_4 = vx + ox_4
        sdy_4 = vy + oy_4
        sdz_4 = vz + oz_4
        psid_4 = (lx_4 * sdx_4 + ly_4 * sdy_4 + lz_4 * sdz_4) * ilw_4
        ws[560 + j] = psid_4  # PSID[4]
        ldx_4 = sdx_4 - wx_4 * psid_4
        ldy_4 = sdy_4 - wy_4 * psid_4
        ldz_4 = sdz_4
        ax_4 = omy * oz_4 - omz * oy_4
        ay_4 = omz * ox_4 - omx * oz_4
        az_4 = omx * oy_4 - omy * ox_4
        psid2_4 = psid_4 * psid_4
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_4 = (lx_4 * ax_4 + ly_4 * ay_4 + lz_4 * az_4 + (lx_4 * uhx_4 + ly_4 * uhy_4) * psid2_4 + (ldx_4 * ldx_4 + ldy_4 * ldy_4 + ldz_4 * ldz_4)) * ilw_4
        aux_4 = wx_4 * cc_4 - uhx_4 * psid2_4
        auy_4 = wy_4 * cc_4 - uhy_4 * psid2_4
        ws[896 + j] = -(b * psid_4) - (k_joint * cc_4 + coupling * (wx_4 * ax_4 + wy_4 * ay_4))  # T0[4]
        # leg 6: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_5 = R00 * px5 + R01 * py5
        ry_5 = R10 * px5 + R11 * py5
        rz_5 = R20 * px5 + R21 * py5
        dx_5 = x + rx_5
        dy_5 = y + ry_5
        dz_5 = (z + rz_5) - h5
        rho2_5 = dx_5 * dx_5 + dy_5 * dy_5
        c_5 = (rho2_5 + dz_5 * dz_5 + a_u2_minus_a_l2) / two_a_u
        margin_5 = rho2_5 - c_5 * c_5
        root_5 = math.sqrt(margin_5)
        cps_5 = (dx_5 * c_5 - dy_5 * root_5) / rho2_5
        sps_5 = (dy_5 * c_5 + dx_5 * root_5) / rho2_5
        ws[376 + j] = cps_5  # CPS[5]
        ws[424 + j] = sps_5  # SPS[5]
        ws[472 + j] = margin_5  # MARGIN[5]
        ws[520 + j] = rho2_5  # RHO2[5]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_5 = a_u * cps_5
        uhy_5 = a_u * sps_5
        wx_5 = -uhy_5
        wy_5 = uhx_5
        lx_5 = dx_5 - uhx_5
        ly_5 = dy_5 - uhy_5
        lz_5 = dz_5
        ilw_5 = 1.0 / (lx_5 * wx_5 + ly_5 * wy_5)
        # row of J_v: [l, r × l] / (l · w)
        J0_5 = lx_5 * ilw_5
        J1_5 = ly_5 * ilw_5
        J2_5 = lz_5 * ilw_5
        J3_5 = (ry_5 * lz_5 - rz_5 * ly_5) * ilw_5
        J4_5 = (rz_5 * lx_5 - rx_5 * lz_5) * ilw_5
        J5_5 = (rx_5 * ly_5 - ry_5 * lx_5) * ilw_5
        ws[816 + j] = J0_5  # JV[30]
        ws[824 + j] = J1_5  # JV[31]
        ws[832 + j] = J2_5  # JV[32]
        ws[840 + j] = J3_5  # JV[33]
        ws[848 + j] = J4_5  # JV[34]
        ws[856 + j] = J5_5  # JV[35]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_5 = k_half * J0_5 + coupling * wx_5
        Q1_5 = k_half * J1_5 + coupling * wy_5
        Q2_5 = k_half * J2_5
        Q3_5 = k_half * J3_5 - coupling * (rz_5 * wy_5)
        Q4_5 = k_half * J4_5 + coupling * (rz_5 * wx_5)
        Q5_5 = k_half * J5_5 + coupling * (rx_5 * wy_5 - ry_5 * wx_5)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_5 = omy * rz_5 - omz * ry_5
        oy_5 = omz * rx_5 - omx * rz_5
        oz_5 = omx * ry_5 - omy * rx_5
        sdx_5 = vx + ox_5
        sdy_5 = vy + oy_5
        sdz_5 = vz + oz_5
        psid_5 = (lx_5 * sdx_5 + ly_5 * sdy_5 + lz_5 * sdz_5) * ilw_5
        ws[568 + j] = psid_5  # PSID[5]
        ldx_5 = sdx_5 - wx_5 * psid_5
        ldy_5 = sdy_5 - wy_5 * psid_5
        ldz_5 = sdz_5
        ax_5 = omy * oz_5 - omz * oy_5
        ay_5 = omz * ox_5 - omx * oz_5
        az_5 = omx * oy_5 - omy * ox_5
        psid2_5 = psid_5 * psid_5
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_5 = (lx_5 * ax_5 + ly_5 * ay_5 + lz_5 * az_5 + (lx_5 * uhx_5 + ly_5 * uhy_5) * psid2_5 + (ldx_5 * ldx_5 + ldy_5 * ldy_5 + ldz_5 * ldz_5)) * ilw_5
        aux_5 = wx_5 * cc_5 - uhx_5 * psid2_5
        auy_5 = wy_5 * cc_5 - uhy_5 * psid2_5
        ws[904 + j] = -(b * psid_5) - (k_joint * cc_5 + coupling * (wx_5 * ax_5 + wy_5 * ay_5))  # T0[5]
        # platform with the six link ends folded in (Σ p_i = 0): inertia in {W}, I_w = R I Rᵀ
        T00 = R00 * Ixx + R01 * Ixy + R02 * Ixz
        T01 = R00 * Ixy + R01 * Iyy + R02 * Iyz
        T02 = R00 * Ixz + R01 * Iyz + R02 * Izz
        T10 = R10 * Ixx + R11 * Ixy + R12 * Ixz
        T11 = R10 * Ixy + R11 * Iyy + R12 * Iyz
        T12 = R10 * Ixz + R11 * Iyz + R12 * Izz
        T20 = R20 * Ixx + R21 * Ixy + R22 * Ixz
        T21 = R20 * Ixy + R21 * Iyy + R22 * Iyz
        T22 = R20 * Ixz + R21 * Iyz + R22 * Izz
        Iw00 = T00 * R00 + T01 * R01 + T02 * R02
        Iw10 = T10 * R00 + T11 * R01 + T12 * R02
        Iw11 = T10 * R10 + T11 * R11 + T12 * R12
        Iw20 = T20 * R00 + T21 * R01 + T22 * R02
        Iw21 = T20 * R10 + T21 * R11 + T22 * R12
        Iw22 = T20 * R20 + T21 * R21 + T22 * R22
        # lower triangle of M_v = blockdiag(m I, I_w) + Σ_i (J_i Q_iᵀ + Q_i J_iᵀ)
        M00 = m_eff + (J0_0 * Q0_0 + Q0_0 * J0_0) + (J0_1 * Q0_1 + Q0_1 * J0_1) + (J0_2 * Q0_2 + Q0_2 * J0_2) + (J0_3 * Q0_3 + Q0_3 * J0_3) + (J0_4 * Q0_4 + Q0_4 * J0_4) + (J0_5 * Q0_5 + Q0_5 * J0_5)
        M10 = (J1_0 * Q0_0 + Q1_0 * J0_0) + (J1_1 * Q0_1 + Q1_1 * J0_1) + (J1_2 * Q0_2 + Q1_2 * J0_2) + (J1_3 * Q0_3 + Q1_3 * J0_3) + (J1_4 * Q0_4 + Q1_4 * J0_4) + (J1_5 * Q0_5 + Q1_5 * J0_5)
        M11 = m_eff + (J1_0 * Q1_0 + Q1_0 * J1_0) + (J1_1 * Q1_1 + Q1_1 * J1_1) + (J1_2 * Q1_2 + Q1_2 * J1_2) + (J1_3 * Q1_3 + Q1_3 * J1_3) + (J1_4 * Q1_4 + Q1_4 * J1_4) + (J1_5 * Q1_5 + Q1_5 * J1_5)
        M20 = (J2_0 * Q0_0 + Q2_0 * J0_0) + (J2_1 * Q0_1 + Q2_1 * J0_1) + (J2_2 * Q0_2 + Q2_2 * J0_2) + (J2_3 * Q0_3 + Q2_3 * J0_3) + (J2_4 * Q0_4 + Q2_4 * J0_4) + (J2_5 * Q0_5 + Q2_5 * J0_5)
        M21 = (J2_0 * Q1_0 + Q2_0 * J1_0) + (J2_1 * Q1_1 + Q2_1 * J1_1) + (J2_2 * Q1_2 + Q2_2 * J1_2) + (J2_3 * Q1_3 + Q2_3 * J1_3) + (J2_4 * Q1_4 + Q2_4 * J1_4) + (J2_5 * Q1_5 + Q2_5 * J1_5)
        M22 = m_eff + (J2_0 * Q2_0 + Q2_0 * J2_0) + (J2_1 * Q2_1 + Q2_1 * J2_1) + (J2_2 * Q2_2 + Q2_2 * J2_2) + (J2_3 * Q2_3 + Q2_3 * J2_3) + (J2_4 * Q2_4 + Q2_4 * J2_4) + (J2_5 * Q2_5 + Q2_5 * J2_5)
        M30 = (J3_0 * Q0_0 + Q3_0 * J0_0) + (J3_1 * Q0_1 + Q3_1 * J0_1) + (J3_2 * Q0_2 + Q3_2 * J0_2) + (J3_3 * Q0_3 + Q3_3 * J0_3) + (J3_4 * Q0_4 + Q3_4 * J0_4) + (J3_5 * Q0_5 + Q3_5 * J0_5)
        M31 = (J3_0 * Q1_0 + Q3_0 * J1_0) + (J3_1 * Q1_1 + Q3_1 * J1_1) + (J3_2 * Q1_2 + Q3_2 * J1_2) + (J3_3 * Q1_3 + Q3_3 * J1_3) + (J3_4 * Q1_4 + Q3_4 * J1_4) + (J3_5 * Q1_5 + Q3_5 * J1_5)
        M32 = (J3_0 * Q2_0 + Q3_0 * J2_0) + (J3_1 * Q2_1 + Q3_1 * J2_1) + (J3_2 * Q2_2 + Q3_2 * J2_2) + (J3_3 * Q2_3 + Q3_3 * J2_3) + (J3_4 * Q2_4 + Q3_4 * J2_4) + (J3_5 * Q2_5 + Q3_5 * J2_5)
        M33 = Iw00 + (J3_0 * Q3_0 + Q3_0 * J3_0) + (J3_1 * Q3_1 + Q3_1 * J3_1) + (J3_2 * Q3_2 + Q3_2 * J3_2) + (J3_3 * Q3_3 + Q3_3 * J3_3) + (J3_4 * Q3_4 + Q3_4 * J3_4) + (J3_5 * Q3_5 + Q3_5 * J3_5)
        M40 = (J4_0 * Q0_0 + Q4_0 * J0_0) + (J4_1 * Q0_1 + Q4_1 * J0_1) + (J4_2 * Q0_2 + Q4_2 * J0_2) + (J4_3 * Q0_3 + Q4_3 * J0_3) + (J4_4 * Q0_4 + Q4_4 * J0_4) + (J4_5 * Q0_5 + Q4_5 * J0_5)
        M41 = (J4_0 * Q1_0 + Q4_0 * J1_0) + (J4_1 * Q1_1 + Q4_1 * J1_1) + (J4_2 * Q1_2 + Q4_2 * J1_2) + (J4_3 * Q1_3 + Q4_3 * J1_3) + (J4_4 * Q1_4 + Q4_4 * J1_4) + (J4_5 * Q1_5 + Q4_5 * J1_5)
        M42 = (J4_0 * Q2_0 + Q4_0 * J2_0) + (J4_1 * Q2_1 + Q4_1 * J2_1) + (J4_2 * Q2_2 + Q4_2 * J2_2) + (J4_3 * Q2_3 + Q4_3 * J2_3) + (J4_4 * Q2_4 + Q4_4 * J2_4) + (J4_5 * Q2_5 + Q4_5 * J2_5)
        M43 = Iw10 + (J4_0 * Q3_0 + Q4_0 * J3_0) + (J4_1 * Q3_1 + Q4_1 * J3_1) + (J4_2 * Q3_2 + Q4_2 * J3_2) + (J4_3 * Q3_3 + Q4_3 * J3_3) + (J4_4 * Q3_4 + Q4_4 * J3_4) + (J4_5 * Q3_5 + Q4_5 * J3_5)
        M44 = Iw11 + (J4_0 * Q4_0 + Q4_0 * J4_0) + (J4_1 * Q4_1 + Q4_1 * J4_1) + (J4_2 * Q4_2 + Q4_2 * J4_2) + (J4_3 * Q4_3 + Q4_3 * J4_3) + (J4_4 * Q4_4 + Q4_4 * J4_4) + (J4_5 * Q4_5 + Q4_5 * J4_5)
        M50 = (J5_0 * Q0_0 + Q5_0 * J0_0) + (J5_1 * Q0_1 + Q5_1 * J0_1) + (J5_2 * Q0_2 + Q5_2 * J0_2) + (J5_3 * Q0_3 + Q5_3 * J0_3) + (J5_4 * Q0_4 + Q5_4 * J0_4) + (J5_5 * Q0_5 + Q5_5 * J0_5)
        M51 = (J5_0 * Q1_0 + Q5_0 * J1_0) + (J5_1 * Q1_1 + Q5_1 * J1_1) + (J5_2 * Q1_2 + Q5_2 * J1_2) + (J5_3 * Q1_3 + Q5_3 * J1_3) + (J5_4 * Q1_4 + Q5_4 * J1_4) + (J5_5 * Q1_5 + Q5_5 * J1_5)
        M52 = (J5_0 * Q2_0 + Q5_0 * J2_0) + (J5_1 * Q2_1 + Q5_1 * J2_1) + (J5_2 * Q2_2 + Q5_2 * J2_2) + (J5_3 * Q2_3 + Q5_3 * J2_3) + (J5_4 * Q2_4 + Q5_4 * J2_4) + (J5_5 * Q2_5 + Q5_5 * J2_5)
        M53 = Iw20 + (J5_0 * Q3_0 + Q5_0 * J3_0) + (J5_1 * Q3_1 + Q5_1 * J3_1) + (J5_2 * Q3_2 + Q5_2 * J3_2) + (J5_3 * Q3_3 + Q5_3 * J3_3) + (J5_4 * Q3_4 + Q5_4 * J3_4) + (J5_5 * Q3_5 + Q5_5 * J3_5)
        M54 = Iw21 + (J5_0 * Q4_0 + Q5_0 * J4_0) + (J5_1 * Q4_1 + Q5_1 * J4_1) + (J5_2 * Q4_2 + Q5_2 * J4_2) + (J5_3 * Q4_3 + Q5_3 * J4_3) + (J5_4 * Q4_4 + Q5_4 * J4_4) + (J5_5 * Q4_5 + Q5_5 * J4_5)
        M55 = Iw22 + (J5_0 * Q5_0 + Q5_0 * J5_0) + (J5_1 * Q5_1 + Q5_1 * J5_1) + (J5_2 * Q5_2 + Q5_2 * J5_2) + (J5_3 * Q5_3 + Q5_3 * J5_3) + (J5_4 * Q5_4 + Q5_4 * J5_4) + (J5_5 * Q5_5 + Q5_5 * J5_5)
        # Cholesky M = L Lᵀ (M is symmetric positive definite); reciprocals of the diagonal are kept
        inv0 = 1.0 / math.sqrt(M00)
        L10 = (M10) * inv0
        inv1 = 1.0 / math.sqrt(M11 - L10 * L10)
        L20 = (M20) * inv0
        L21 = (M21 - L20 * L10) * inv1
        inv2 = 1.0 / math.sqrt(M22 - L20 * L20 - L21 * L21)
        L30 = (M30) * inv0
        L31 = (M31 - L30 * L10) * inv1
        L32 = (M32 - L30 * L20 - L31 * L21) * inv2
        inv3 = 1.0 / math.sqrt(M33 - L30 * L30 - L31 * L31 - L32 * L32)
        L40 = (M40) * inv0
        L41 = (M41 - L40 * L10) * inv1
        L42 = (M42 - L40 * L20 - L41 * L21) * inv2
        L43 = (M43 - L40 * L30 - L41 * L31 - L42 * L32) * inv3
        inv4 = 1.0 / math.sqrt(M44 - L40 * L40 - L41 * L41 - L42 * L42 - L43 * L43)
        L50 = (M50) * inv0
        L51 = (M51 - L50 * L10) * inv1
        L52 = (M52 - L50 * L20 - L51 * L21) * inv2
        L53 = (M53 - L50 * L30 - L51 * L31 - L52 * L32) * inv3
        L54 = (M54 - L50 * L40 - L51 * L41 - L52 * L42 - L53 * L43) * inv4
        inv5 = 1.0 / math.sqrt(M55 - L50 * L50 - L51 * L51 - L52 * L52 - L53 * L53 - L54 * L54)
        ws[960 + j] = L10  # CHOL[0]
        ws[968 + j] = L20  # CHOL[1]
        ws[976 + j] = L21  # CHOL[2]
        ws[984 + j] = L30  # CHOL[3]
        ws[992 + j] = L31  # CHOL[4]
        ws[1000 + j] = L32  # CHOL[5]
        ws[1008 + j] = L40  # CHOL[6]
        ws[1016 + j] = L41  # CHOL[7]
        ws[1024 + j] = L42  # CHOL[8]
        ws[1032 + j] = L43  # CHOL[9]
        ws[1040 + j] = L50  # CHOL[10]
        ws[1048 + j] = L51  # CHOL[11]
        ws[1056 + j] = L52  # CHOL[12]
        ws[1064 + j] = L53  # CHOL[13]
        ws[1072 + j] = L54  # CHOL[14]
        ws[1080 + j] = inv0  # CHOLINV[0]
        ws[1088 + j] = inv1  # CHOLINV[1]
        ws[1096 + j] = inv2  # CHOLINV[2]
        ws[1104 + j] = inv3  # CHOLINV[3]
        ws[1112 + j] = inv4  # CHOLINV[4]
        ws[1120 + j] = inv5  # CHOLINV[5]
        # rhs without τ: gravity (only its z force: Σ r_i = 0) minus the platform-side bias, which is
        # ω × I_w ω + the link ends' inertia forces m_l/6 a_U0 at the spherical joints
        hx = Iw00 * omx + Iw10 * omy + Iw20 * omz
        hy = Iw10 * omx + Iw11 * omy + Iw21 * omz
        hz = Iw20 * omx + Iw21 * omy + Iw22 * omz
        ws[912 + j] = -(coupling * (aux_0 + aux_1 + aux_2 + aux_3 + aux_4 + aux_5))  # RHS0[0]
        ws[920 + j] = -(coupling * (auy_0 + auy_1 + auy_2 + auy_3 + auy_4 + auy_5))  # RHS0[1]
        ws[928 + j] = gravity_force  # RHS0[2]
        ws[936 + j] = -(omy * hz - omz * hy) + coupling * (rz_0 * auy_0 + rz_1 * auy_1 + rz_2 * auy_2 + rz_3 * auy_3 + rz_4 * auy_4 + rz_5 * auy_5)  # RHS0[3]
        ws[944 + j] = -(omz * hx - omx * hz) - coupling * (rz_0 * aux_0 + rz_1 * aux_1 + rz_2 * aux_2 + rz_3 * aux_3 + rz_4 * aux_4 + rz_5 * aux_5)  # RHS0[4]
        ws[952 + j] = -(omx * hy - omy * hx) - coupling * ((rx_0 * auy_0 - ry_0 * aux_0) + (rx_1 * auy_1 - ry_1 * aux_1) + (rx_2 * auy_2 - ry_2 * aux_2) + (rx_3 * auy_3 - ry_3 * aux_3) + (rx_4 * auy_4 - ry_4 * aux_4) + (rx_5 * auy_5 - ry_5 * aux_5))  # RHS0[5]


@njit(cache=True, error_model="numpy")
def _coulomb(ws):
    """Coulomb friction: T0 -= τ_c tanh(ψ'/v) for each leg at the stage state (PSID), each lane with its
    own τ_c and v (a lane without Coulomb friction subtracts 0, which changes no bit of T0).
    """
    for j in range(8):
        coulomb = ws[2008 + j]  # P[33]
        coulomb_velocity = ws[2016 + j]  # P[34]
        ws[864 + j] = ws[864 + j] - coulomb * math.tanh(ws[528 + j] / coulomb_velocity)  # T0[0], T0[0], PSID[0]
        ws[872 + j] = ws[872 + j] - coulomb * math.tanh(ws[536 + j] / coulomb_velocity)  # T0[1], T0[1], PSID[1]
        ws[880 + j] = ws[880 + j] - coulomb * math.tanh(ws[544 + j] / coulomb_velocity)  # T0[2], T0[2], PSID[2]
        ws[888 + j] = ws[888 + j] - coulomb * math.tanh(ws[552 + j] / coulomb_velocity)  # T0[3], T0[3], PSID[3]
        ws[896 + j] = ws[896 + j] - coulomb * math.tanh(ws[560 + j] / coulomb_velocity)  # T0[4], T0[4], PSID[4]
        ws[904 + j] = ws[904 + j] - coulomb * math.tanh(ws[568 + j] / coulomb_velocity)  # T0[5], T0[5], PSID[5]


@njit(cache=True, error_model="numpy")
def _finish(ws):
    """Pose accelerations ACC of the stage under the held torque TAU: solve M_v (O'', α) = rhs
    with the Cholesky factor, then θ'' = E⁻¹ (α - E' θ') (sim.kinematics.euler_rates_from_omega).
    """
    for j in range(8):
        s0 = ws[1176 + j] + ws[864 + j]  # TAU[0], T0[0]
        s1 = ws[1184 + j] + ws[872 + j]  # TAU[1], T0[1]
        s2 = ws[1192 + j] + ws[880 + j]  # TAU[2], T0[2]
        s3 = ws[1200 + j] + ws[888 + j]  # TAU[3], T0[3]
        s4 = ws[1208 + j] + ws[896 + j]  # TAU[4], T0[4]
        s5 = ws[1216 + j] + ws[904 + j]  # TAU[5], T0[5]
        r0 = ws[912 + j] + ws[576 + j] * s0 + ws[624 + j] * s1 + ws[672 + j] * s2 + ws[720 + j] * s3 + ws[768 + j] * s4 + ws[816 + j] * s5
        r1 = ws[920 + j] + ws[584 + j] * s0 + ws[632 + j] * s1 + ws[680 + j] * s2 + ws[728 + j] * s3 + ws[776 + j] * s4 + ws[824 + j] * s5
        r2 = ws[928 + j] + ws[592 + j] * s0 + ws[640 + j] * s1 + ws[688 + j] * s2 + ws[736 + j] * s3 + ws[784 + j] * s4 + ws[832 + j] * s5
        r3 = ws[936 + j] + ws[600 + j] * s0 + ws[648 + j] * s1 + ws[696 + j] * s2 + ws[744 + j] * s3 + ws[792 + j] * s4 + ws[840 + j] * s5
        r4 = ws[944 + j] + ws[608 + j] * s0 + ws[656 + j] * s1 + ws[704 + j] * s2 + ws[752 + j] * s3 + ws[800 + j] * s4 + ws[848 + j] * s5
        r5 = ws[952 + j] + ws[616 + j] * s0 + ws[664 + j] * s1 + ws[712 + j] * s2 + ws[760 + j] * s3 + ws[808 + j] * s4 + ws[856 + j] * s5
        inv0 = ws[1080 + j]  # CHOLINV[0]
        L10 = ws[960 + j]  # CHOL[0]
        inv1 = ws[1088 + j]  # CHOLINV[1]
        L20 = ws[968 + j]  # CHOL[1]
        L21 = ws[976 + j]  # CHOL[2]
        inv2 = ws[1096 + j]  # CHOLINV[2]
        L30 = ws[984 + j]  # CHOL[3]
        L31 = ws[992 + j]  # CHOL[4]
        L32 = ws[1000 + j]  # CHOL[5]
        inv3 = ws[1104 + j]  # CHOLINV[3]
        L40 = ws[1008 + j]  # CHOL[6]
        L41 = ws[1016 + j]  # CHOL[7]
        L42 = ws[1024 + j]  # CHOL[8]
        L43 = ws[1032 + j]  # CHOL[9]
        inv4 = ws[1112 + j]  # CHOLINV[4]
        L50 = ws[1040 + j]  # CHOL[10]
        L51 = ws[1048 + j]  # CHOL[11]
        L52 = ws[1056 + j]  # CHOL[12]
        L53 = ws[1064 + j]  # CHOL[13]
        L54 = ws[1072 + j]  # CHOL[14]
        inv5 = ws[1120 + j]  # CHOLINV[5]
        # forward substitution L y = r, then back substitution Lᵀ a = y
        y0 = (r0) * inv0
        y1 = (r1 - L10 * y0) * inv1
        y2 = (r2 - L20 * y0 - L21 * y1) * inv2
        y3 = (r3 - L30 * y0 - L31 * y1 - L32 * y2) * inv3
        y4 = (r4 - L40 * y0 - L41 * y1 - L42 * y2 - L43 * y3) * inv4
        y5 = (r5 - L50 * y0 - L51 * y1 - L52 * y2 - L53 * y3 - L54 * y4) * inv5
        a5 = (y5) * inv5
        a4 = (y4 - L54 * a5) * inv4
        a3 = (y3 - L43 * a4 - L53 * a5) * inv3
        a2 = (y2 - L32 * a3 - L42 * a4 - L52 * a5) * inv2
        a1 = (y1 - L21 * a2 - L31 * a3 - L41 * a4 - L51 * a5) * inv1
        a0 = (y0 - L10 * a1 - L20 * a2 - L30 * a3 - L40 * a4 - L50 * a5) * inv0
        cp = ws[304 + j]  # TRIG[2]
        sp = ws[312 + j]  # TRIG[3]
        cy = ws[320 + j]  # TRIG[4]
        sy = ws[328 + j]  # TRIG[5]
        roll_d = ws[168 + j]  # VS[3]
        pitch_d = ws[176 + j]  # VS[4]
        yaw_d = ws[184 + j]  # VS[5]
        # E' θ' in the operation order of sim.kinematics.euler_rate_dot_times_rates
        b0 = a3 - ((-sy * cp * yaw_d - cy * sp * pitch_d) * roll_d - cy * yaw_d * pitch_d)
        b1 = a4 - ((cy * cp * yaw_d - sy * sp * pitch_d) * roll_d - sy * yaw_d * pitch_d)
        b2 = a5 - (-cp * pitch_d * roll_d)
        roll_dd = (cy * b0 + sy * b1) / cp
        ws[1128 + j] = a0  # ACC[0]
        ws[1136 + j] = a1  # ACC[1]
        ws[1144 + j] = a2  # ACC[2]
        ws[1152 + j] = roll_dd  # ACC[3]
        ws[1160 + j] = -sy * b0 + cy * b1  # ACC[4]
        ws[1168 + j] = b2 + sp * roll_dd  # ACC[5]


@njit(cache=True, error_model="numpy")
def _rk(ws, stage, dt):
    """RK4 bookkeeping after stage 1…4, in the operation order of sim.engines.numpy.rk4_step: the sums
    SX, SV of k1 + 2 k2 + 2 k3 + k4, the next stage's state XS, VS, and after stage 4 the new X, V.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    if stage == 1:
        for j in range(8):
            ws[192 + j] = ws[144 + j]  # SX[0], VS[0]
            ws[240 + j] = ws[1128 + j]  # SV[0], ACC[0]
            ws[96 + j] = ws[0 + j] + half * ws[144 + j]  # XS[0], X[0], VS[0]
            ws[144 + j] = ws[48 + j] + half * ws[1128 + j]  # VS[0], V[0], ACC[0]
            ws[200 + j] = ws[152 + j]  # SX[1], VS[1]
            ws[248 + j] = ws[1136 + j]  # SV[1], ACC[1]
            ws[104 + j] = ws[8 + j] + half * ws[152 + j]  # XS[1], X[1], VS[1]
            ws[152 + j] = ws[56 + j] + half * ws[1136 + j]  # VS[1], V[1], ACC[1]
            ws[208 + j] = ws[160 + j]  # SX[2], VS[2]
            ws[256 + j] = ws[1144 + j]  # SV[2], ACC[2]
            ws[112 + j] = ws[16 + j] + half * ws[160 + j]  # XS[2], X[2], VS[2]
            ws[160 + j] = ws[64 + j] + half * ws[1144 + j]  # VS[2], V[2], ACC[2]
            ws[216 + j] = ws[168 + j]  # SX[3], VS[3]
            ws[264 + j] = ws[1152 + j]  # SV[3], ACC[3]
            ws[120 + j] = ws[24 + j] + half * ws[168 + j]  # XS[3], X[3], VS[3]
            ws[168 + j] = ws[72 + j] + half * ws[1152 + j]  # VS[3], V[3], ACC[3]
            ws[224 + j] = ws[176 + j]  # SX[4], VS[4]
            ws[272 + j] = ws[1160 + j]  # SV[4], ACC[4]
            ws[128 + j] = ws[32 + j] + half * ws[176 + j]  # XS[4], X[4], VS[4]
            ws[176 + j] = ws[80 + j] + half * ws[1160 + j]  # VS[4], V[4], ACC[4]
            ws[232 + j] = ws[184 + j]  # SX[5], VS[5]
            ws[280 + j] = ws[1168 + j]  # SV[5], ACC[5]
            ws[136 + j] = ws[40 + j] + half * ws[184 + j]  # XS[5], X[5], VS[5]
            ws[184 + j] = ws[88 + j] + half * ws[1168 + j]  # VS[5], V[5], ACC[5]
    elif stage == 2 or stage == 3:
        step = half if stage == 2 else dt
        for j in range(8):
            ws[192 + j] = ws[192 + j] + 2.0 * ws[144 + j]  # SX[0], SX[0], VS[0]
            ws[240 + j] = ws[240 + j] + 2.0 * ws[1128 + j]  # SV[0], SV[0], ACC[0]
            ws[96 + j] = ws[0 + j] + step * ws[144 + j]  # XS[0], X[0], VS[0]
            ws[144 + j] = ws[48 + j] + step * ws[1128 + j]  # VS[0], V[0], ACC[0]
            ws[200 + j] = ws[200 + j] + 2.0 * ws[152 + j]  # SX[1], SX[1], VS[1]
            ws[248 + j] = ws[248 + j] + 2.0 * ws[1136 + j]  # SV[1], SV[1], ACC[1]
            ws[104 + j] = ws[8 + j] + step * ws[152 + j]  # XS[1], X[1], VS[1]
            ws[152 + j] = ws[56 + j] + step * ws[1136 + j]  # VS[1], V[1], ACC[1]
            ws[208 + j] = ws[208 + j] + 2.0 * ws[160 + j]  # SX[2], SX[2], VS[2]
            ws[256 + j] = ws[256 + j] + 2.0 * ws[1144 + j]  # SV[2], SV[2], ACC[2]
            ws[112 + j] = ws[16 + j] + step * ws[160 + j]  # XS[2], X[2], VS[2]
            ws[160 + j] = ws[64 + j] + step * ws[1144 + j]  # VS[2], V[2], ACC[2]
            ws[216 + j] = ws[216 + j] + 2.0 * ws[168 + j]  # SX[3], SX[3], VS[3]
            ws[264 + j] = ws[264 + j] + 2.0 * ws[1152 + j]  # SV[3], SV[3], ACC[3]
            ws[120 + j] = ws[24 + j] + step * ws[168 + j]  # XS[3], X[3], VS[3]
            ws[168 + j] = ws[72 + j] + step * ws[1152 + j]  # VS[3], V[3], ACC[3]
            ws[224 + j] = ws[224 + j] + 2.0 * ws[176 + j]  # SX[4], SX[4], VS[4]
            ws[272 + j] = ws[272 + j] + 2.0 * ws[1160 + j]  # SV[4], SV[4], ACC[4]
            ws[128 + j] = ws[32 + j] + step * ws[176 + j]  # XS[4], X[4], VS[4]
            ws[176 + j] = ws[80 + j] + step * ws[1160 + j]  # VS[4], V[4], ACC[4]
            ws[232 + j] = ws[232 + j] + 2.0 * ws[184 + j]  # SX[5], SX[5], VS[5]
            ws[280 + j] = ws[280 + j] + 2.0 * ws[1168 + j]  # SV[5], SV[5], ACC[5]
            ws[136 + j] = ws[40 + j] + step * ws[184 + j]  # XS[5], X[5], VS[5]
            ws[184 + j] = ws[88 + j] + step * ws[1168 + j]  # VS[5], V[5], ACC[5]
    else:
        for j in range(8):
            x_new = ws[0 + j] + sixth * (ws[192 + j] + ws[144 + j])  # X[0], SX[0], VS[0]
            v_new = ws[48 + j] + sixth * (ws[240 + j] + ws[1128 + j])  # V[0], SV[0], ACC[0]
            ws[0 + j] = x_new  # X[0]
            ws[48 + j] = v_new  # V[0]
            ws[96 + j] = x_new  # XS[0]
            ws[144 + j] = v_new  # VS[0]
            x_new = ws[8 + j] + sixth * (ws[200 + j] + ws[152 + j])  # X[1], SX[1], VS[1]
            v_new = ws[56 + j] + sixth * (ws[248 + j] + ws[1136 + j])  # V[1], SV[1], ACC[1]
            ws[8 + j] = x_new  # X[1]
            ws[56 + j] = v_new  # V[1]
            ws[104 + j] = x_new  # XS[1]
            ws[152 + j] = v_new  # VS[1]
            x_new = ws[16 + j] + sixth * (ws[208 + j] + ws[160 + j])  # X[2], SX[2], VS[2]
            v_new = ws[64 + j] + sixth * (ws[256 + j] + ws[1144 + j])  # V[2], SV[2], ACC[2]
            ws[16 + j] = x_new  # X[2]
            ws[64 + j] = v_new  # V[2]
            ws[112 + j] = x_new  # XS[2]
            ws[160 + j] = v_new  # VS[2]
            x_new = ws[24 + j] + sixth * (ws[216 + j] + ws[168 + j])  # X[3], SX[3], VS[3]
            v_new = ws[72 + j] + sixth * (ws[264 + j] + ws[1152 + j])  # V[3], SV[3], ACC[3]
            ws[24 + j] = x_new  # X[3]
            ws[72 + j] = v_new  # V[3]
            ws[120 + j] = x_new  # XS[3]
            ws[168 + j] = v_new  # VS[3]
            x_new = ws[32 + j] + sixth * (ws[224 + j] + ws[176 + j])  # X[4], SX[4], VS[4]
            v_new = ws[80 + j] + sixth * (ws[272 + j] + ws[1160 + j])  # V[4], SV[4], ACC[4]
            ws[32 + j] = x_new  # X[4]
            ws[80 + j] = v_new  # V[4]
            ws[128 + j] = x_new  # XS[4]
            ws[176 + j] = v_new  # VS[4]
            x_new = ws[40 + j] + sixth * (ws[232 + j] + ws[184 + j])  # X[5], SX[5], VS[5]
            v_new = ws[88 + j] + sixth * (ws[280 + j] + ws[1168 + j])  # V[5], SV[5], ACC[5]
            ws[40 + j] = x_new  # X[5]
            ws[88 + j] = v_new  # V[5]
            ws[136 + j] = x_new  # XS[5]
            ws[184 + j] = v_new  # VS[5]


@njit(cache=True, error_model="numpy")
def _sample(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X, rec_psi, rec_tau, rec_measured):
    """Sample k of the closed loop for each lane (sim.engines.numpy.run, steps 1-3).

    From the stage-1 kinematics at X (CPS, SPS, MARGIN, RHO2): the true ψ(k) unwrapped against
    ψ(k-1), the divergence test, the cost sums, the measurement (noise, encoder, delay: sim.sensor),
    the controller, the actuator lag and the clipped torque TAU. A lane
    that diverges records k in KDIV; from then on its state is pinned to the reference with zero
    torque so that it computes only finite, harmless numbers. Lanes start..start+7 are
    lanes start… of the batch, of scenarios `scenarios`; those ≥ n are padding and record nothing.
    history: the block's delay line, measurement of slot q, joint i, lane j at (q * 6 + i) * 8 + j.
    Returns (lanes alive, lanes that diverged at this sample).
    """
    alive = 0
    died = 0
    for j in range(8):
        s = scenarios[j]
        if ws[1720 + j] == 0.0:  # ALIVE
            _pin(ws, j, s, k, tracks)
            continue
        prev0 = ws[1272 + j]  # PSI[0]
        d0 = math.atan2(ws[384 + j], ws[336 + j]) - prev0 + PI  # SPS[0], CPS[0]
        psi0 = prev0 + ((d0 - TWO_PI * math.floor(d0 / TWO_PI)) - PI)
        je0 = tracks[s, k, PSI_REF, 0] - psi0
        prev1 = ws[1280 + j]  # PSI[1]
        d1 = math.atan2(ws[392 + j], ws[344 + j]) - prev1 + PI  # SPS[1], CPS[1]
        psi1 = prev1 + ((d1 - TWO_PI * math.floor(d1 / TWO_PI)) - PI)
        je1 = tracks[s, k, PSI_REF, 1] - psi1
        prev2 = ws[1288 + j]  # PSI[2]
        d2 = math.atan2(ws[400 + j], ws[352 + j]) - prev2 + PI  # SPS[2], CPS[2]
        psi2 = prev2 + ((d2 - TWO_PI * math.floor(d2 / TWO_PI)) - PI)
        je2 = tracks[s, k, PSI_REF, 2] - psi2
        prev3 = ws[1296 + j]  # PSI[3]
        d3 = math.atan2(ws[408 + j], ws[360 + j]) - prev3 + PI  # SPS[3], CPS[3]
        psi3 = prev3 + ((d3 - TWO_PI * math.floor(d3 / TWO_PI)) - PI)
        je3 = tracks[s, k, PSI_REF, 3] - psi3
        prev4 = ws[1304 + j]  # PSI[4]
        d4 = math.atan2(ws[416 + j], ws[368 + j]) - prev4 + PI  # SPS[4], CPS[4]
        psi4 = prev4 + ((d4 - TWO_PI * math.floor(d4 / TWO_PI)) - PI)
        je4 = tracks[s, k, PSI_REF, 4] - psi4
        prev5 = ws[1312 + j]  # PSI[5]
        d5 = math.atan2(ws[424 + j], ws[376 + j]) - prev5 + PI  # SPS[5], CPS[5]
        psi5 = prev5 + ((d5 - TWO_PI * math.floor(d5 / TWO_PI)) - PI)
        je5 = tracks[s, k, PSI_REF, 5] - psi5
        ok = (
            math.isfinite(ws[0 + j]) and  # X[0]
            math.isfinite(ws[8 + j]) and  # X[1]
            math.isfinite(ws[16 + j]) and  # X[2]
            math.isfinite(ws[24 + j]) and  # X[3]
            math.isfinite(ws[32 + j]) and  # X[4]
            math.isfinite(ws[40 + j]) and  # X[5]
            math.isfinite(ws[48 + j]) and  # V[0]
            math.isfinite(ws[56 + j]) and  # V[1]
            math.isfinite(ws[64 + j]) and  # V[2]
            math.isfinite(ws[72 + j]) and  # V[3]
            math.isfinite(ws[80 + j]) and  # V[4]
            math.isfinite(ws[88 + j]) and  # V[5]
            ws[432 + j] >= 0.0 and  # MARGIN[0]
            ws[440 + j] >= 0.0 and  # MARGIN[1]
            ws[448 + j] >= 0.0 and  # MARGIN[2]
            ws[456 + j] >= 0.0 and  # MARGIN[3]
            ws[464 + j] >= 0.0 and  # MARGIN[4]
            ws[472 + j] >= 0.0 and  # MARGIN[5]
            ws[480 + j] > 0.0 and  # RHO2[0]
            ws[488 + j] > 0.0 and  # RHO2[1]
            ws[496 + j] > 0.0 and  # RHO2[2]
            ws[504 + j] > 0.0 and  # RHO2[3]
            ws[512 + j] > 0.0 and  # RHO2[4]
            ws[520 + j] > 0.0 and  # RHO2[5]
            abs(je0) <= PI and
            abs(je1) <= PI and
            abs(je2) <= PI and
            abs(je3) <= PI and
            abs(je4) <= PI and
            abs(je5) <= PI
        )
        if not ok:
            ws[1720 + j] = 0.0  # ALIVE
            ws[1728 + j] = k  # KDIV
            died += 1
            _pin(ws, j, s, k, tracks)
            continue
        alive += 1
        # Eq. 12 and the e_MS sum: squared_sum(joint) + squared_sum(pose), each left to right
        pe0 = tracks[s, k, X_REF, 0] - ws[0 + j]  # X[0]
        pe1 = tracks[s, k, X_REF, 1] - ws[8 + j]  # X[1]
        pe2 = tracks[s, k, X_REF, 2] - ws[16 + j]  # X[2]
        pe3 = tracks[s, k, X_REF, 3] - ws[24 + j]  # X[3]
        pe4 = tracks[s, k, X_REF, 4] - ws[32 + j]  # X[4]
        pe5 = tracks[s, k, X_REF, 5] - ws[40 + j]  # X[5]
        ws[1608 + j] = ws[1608 + j] + ((je0 * je0 + je1 * je1 + je2 * je2 + je3 * je3 + je4 * je4 + je5 * je5) + (pe0 * pe0 + pe1 * pe1 + pe2 * pe2 + pe3 * pe3 + pe4 * pe4 + pe5 * pe5))  # COST, COST
        jd0 = je0 * RAD_TO_DEG
        jd1 = je1 * RAD_TO_DEG
        jd2 = je2 * RAD_TO_DEG
        jd3 = je3 * RAD_TO_DEG
        jd4 = je4 * RAD_TO_DEG
        jd5 = je5 * RAD_TO_DEG
        ws[1616 + j] = ws[1616 + j] + (jd0 * jd0 + jd1 * jd1 + jd2 * jd2 + jd3 * jd3 + jd4 * jd4 + jd5 * jd5)  # JSQ, JSQ
        # the encoder: noise, then the nearest level (sim.sensor.quantise), then the delay line
        m0 = psi0 + tracks[s, k, NOISE, 0]
        m1 = psi1 + tracks[s, k, NOISE, 1]
        m2 = psi2 + tracks[s, k, NOISE, 2]
        m3 = psi3 + tracks[s, k, NOISE, 3]
        m4 = psi4 + tracks[s, k, NOISE, 4]
        m5 = psi5 + tracks[s, k, NOISE, 5]
        resolution = ws[2040 + j]  # P[37]
        if resolution != 0.0:
            m0 = math.floor(m0 / resolution + 0.5) * resolution
            m1 = math.floor(m1 / resolution + 0.5) * resolution
            m2 = math.floor(m2 / resolution + 0.5) * resolution
            m3 = math.floor(m3 / resolution + 0.5) * resolution
            m4 = math.floor(m4 / resolution + 0.5) * resolution
            m5 = math.floor(m5 / resolution + 0.5) * resolution
        delay = int(ws[2048 + j])  # P[38]
        if delay != 0:
            slot = (k % (delay + 1)) * 6 * 8 + j
            back = (max(k - delay, 0) % (delay + 1)) * 6 * 8 + j
            history[slot + 0] = m0
            history[slot + 8] = m1
            history[slot + 16] = m2
            history[slot + 24] = m3
            history[slot + 32] = m4
            history[slot + 40] = m5
            m0 = history[back + 0]
            m1 = history[back + 8]
            m2 = history[back + 16]
            m3 = history[back + 24]
            m4 = history[back + 32]
            m5 = history[back + 40]
        e0 = tracks[s, k, PSI_REF, 0] - m0
        e1 = tracks[s, k, PSI_REF, 1] - m1
        e2 = tracks[s, k, PSI_REF, 2] - m2
        e3 = tracks[s, k, PSI_REF, 3] - m3
        e4 = tracks[s, k, PSI_REF, 4] - m4
        e5 = tracks[s, k, PSI_REF, 5] - m5
        if controller == PID:
            state_e_prev0 = ws[1320 + j]  # C0[0]
            state_e_prev1 = ws[1328 + j]  # C0[1]
            state_e_prev2 = ws[1336 + j]  # C0[2]
            state_e_prev3 = ws[1344 + j]  # C0[3]
            state_e_prev4 = ws[1352 + j]  # C0[4]
            state_e_prev5 = ws[1360 + j]  # C0[5]
            state_integral0 = ws[1368 + j]  # C1[0]
            state_integral1 = ws[1376 + j]  # C1[1]
            state_integral2 = ws[1384 + j]  # C1[2]
            state_integral3 = ws[1392 + j]  # C1[3]
            state_integral4 = ws[1400 + j]  # C1[4]
            state_integral5 = ws[1408 + j]  # C1[5]
            integral0 = state_integral0 + e0
            integral1 = state_integral1 + e1
            integral2 = state_integral2 + e2
            integral3 = state_integral3 + e3
            integral4 = state_integral4 + e4
            integral5 = state_integral5 + e5
            command0 = ws[1416 + j] * e0 + ws[1464 + j] * (dt * integral0) + ws[1512 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt)  # G0[0], G1[0], G2[0]
            command1 = ws[1424 + j] * e1 + ws[1472 + j] * (dt * integral1) + ws[1520 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt)  # G0[1], G1[1], G2[1]
            command2 = ws[1432 + j] * e2 + ws[1480 + j] * (dt * integral2) + ws[1528 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt)  # G0[2], G1[2], G2[2]
            command3 = ws[1440 + j] * e3 + ws[1488 + j] * (dt * integral3) + ws[1536 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt)  # G0[3], G1[3], G2[3]
            command4 = ws[1448 + j] * e4 + ws[1496 + j] * (dt * integral4) + ws[1544 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt)  # G0[4], G1[4], G2[4]
            command5 = ws[1456 + j] * e5 + ws[1504 + j] * (dt * integral5) + ws[1552 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt)  # G0[5], G1[5], G2[5]
            ws[1320 + j] = e0  # C0[0]
            ws[1328 + j] = e1  # C0[1]
            ws[1336 + j] = e2  # C0[2]
            ws[1344 + j] = e3  # C0[3]
            ws[1352 + j] = e4  # C0[4]
            ws[1360 + j] = e5  # C0[5]
            ws[1368 + j] = integral0  # C1[0]
            ws[1376 + j] = integral1  # C1[1]
            ws[1384 + j] = integral2  # C1[2]
            ws[1392 + j] = integral3  # C1[3]
            ws[1400 + j] = integral4  # C1[4]
            ws[1408 + j] = integral5  # C1[5]
        elif controller == FIC_POSITIONAL:
            state_e_prev0 = ws[1320 + j]  # C0[0]
            state_e_prev1 = ws[1328 + j]  # C0[1]
            state_e_prev2 = ws[1336 + j]  # C0[2]
            state_e_prev3 = ws[1344 + j]  # C0[3]
            state_e_prev4 = ws[1352 + j]  # C0[4]
            state_e_prev5 = ws[1360 + j]  # C0[5]
            command0 = ws[1512 + j] * _fuzzy(_clip(ws[1416 + j] * e0, 1.0), _clip(ws[1464 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt), 1.0), table)  # G2[0], G0[0], G1[0]
            command1 = ws[1520 + j] * _fuzzy(_clip(ws[1424 + j] * e1, 1.0), _clip(ws[1472 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt), 1.0), table)  # G2[1], G0[1], G1[1]
            command2 = ws[1528 + j] * _fuzzy(_clip(ws[1432 + j] * e2, 1.0), _clip(ws[1480 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt), 1.0), table)  # G2[2], G0[2], G1[2]
            command3 = ws[1536 + j] * _fuzzy(_clip(ws[1440 + j] * e3, 1.0), _clip(ws[1488 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt), 1.0), table)  # G2[3], G0[3], G1[3]
            command4 = ws[1544 + j] * _fuzzy(_clip(ws[1448 + j] * e4, 1.0), _clip(ws[1496 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt), 1.0), table)  # G2[4], G0[4], G1[4]
            command5 = ws[1552 + j] * _fuzzy(_clip(ws[1456 + j] * e5, 1.0), _clip(ws[1504 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt), 1.0), table)  # G2[5], G0[5], G1[5]
            ws[1320 + j] = e0  # C0[0]
            ws[1328 + j] = e1  # C0[1]
            ws[1336 + j] = e2  # C0[2]
            ws[1344 + j] = e3  # C0[3]
            ws[1352 + j] = e4  # C0[4]
            ws[1360 + j] = e5  # C0[5]
        elif controller == FIC_INCREMENTAL:
            state_e_prev0 = ws[1320 + j]  # C0[0]
            state_e_prev1 = ws[1328 + j]  # C0[1]
            state_e_prev2 = ws[1336 + j]  # C0[2]
            state_e_prev3 = ws[1344 + j]  # C0[3]
            state_e_prev4 = ws[1352 + j]  # C0[4]
            state_e_prev5 = ws[1360 + j]  # C0[5]
            command0 = ws[1176 + j] + ws[1512 + j] * _fuzzy(_clip(ws[1416 + j] * e0, 1.0), _clip(ws[1464 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt), 1.0), table)
            command1 = ws[1184 + j] + ws[1520 + j] * _fuzzy(_clip(ws[1424 + j] * e1, 1.0), _clip(ws[1472 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt), 1.0), table)
            command2 = ws[1192 + j] + ws[1528 + j] * _fuzzy(_clip(ws[1432 + j] * e2, 1.0), _clip(ws[1480 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt), 1.0), table)
            command3 = ws[1200 + j] + ws[1536 + j] * _fuzzy(_clip(ws[1440 + j] * e3, 1.0), _clip(ws[1488 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt), 1.0), table)
            command4 = ws[1208 + j] + ws[1544 + j] * _fuzzy(_clip(ws[1448 + j] * e4, 1.0), _clip(ws[1496 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt), 1.0), table)
            command5 = ws[1216 + j] + ws[1552 + j] * _fuzzy(_clip(ws[1456 + j] * e5, 1.0), _clip(ws[1504 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt), 1.0), table)
            ws[1320 + j] = e0  # C0[0]
            ws[1328 + j] = e1  # C0[1]
            ws[1336 + j] = e2  # C0[2]
            ws[1344 + j] = e3  # C0[3]
            ws[1352 + j] = e4  # C0[4]
            ws[1360 + j] = e5  # C0[5]
        elif controller == OBSERVER_PD:
            state_e_hat0 = ws[1320 + j]  # C0[0]
            state_e_hat1 = ws[1328 + j]  # C0[1]
            state_e_hat2 = ws[1336 + j]  # C0[2]
            state_e_hat3 = ws[1344 + j]  # C0[3]
            state_e_hat4 = ws[1352 + j]  # C0[4]
            state_e_hat5 = ws[1360 + j]  # C0[5]
            state_e_hat_rate0 = ws[1368 + j]  # C1[0]
            state_e_hat_rate1 = ws[1376 + j]  # C1[1]
            state_e_hat_rate2 = ws[1384 + j]  # C1[2]
            state_e_hat_rate3 = ws[1392 + j]  # C1[3]
            state_e_hat_rate4 = ws[1400 + j]  # C1[4]
            state_e_hat_rate5 = ws[1408 + j]  # C1[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = ws[1416 + j] * state_e_hat0 + ws[1464 + j] * state_e_hat_rate0  # G0[0], G1[0]
            command1 = ws[1424 + j] * state_e_hat1 + ws[1472 + j] * state_e_hat_rate1  # G0[1], G1[1]
            command2 = ws[1432 + j] * state_e_hat2 + ws[1480 + j] * state_e_hat_rate2  # G0[2], G1[2]
            command3 = ws[1440 + j] * state_e_hat3 + ws[1488 + j] * state_e_hat_rate3  # G0[3], G1[3]
            command4 = ws[1448 + j] * state_e_hat4 + ws[1496 + j] * state_e_hat_rate4  # G0[4], G1[4]
            command5 = ws[1456 + j] * state_e_hat5 + ws[1504 + j] * state_e_hat_rate5  # G0[5], G1[5]
            ws[1320 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[1560 + j] * innovation0)  # C0[0], G3[0]
            ws[1328 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[1568 + j] * innovation1)  # C0[1], G3[1]
            ws[1336 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[1576 + j] * innovation2)  # C0[2], G3[2]
            ws[1344 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[1584 + j] * innovation3)  # C0[3], G3[3]
            ws[1352 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[1592 + j] * innovation4)  # C0[4], G3[4]
            ws[1360 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[1600 + j] * innovation5)  # C0[5], G3[5]
            ws[1368 + j] = state_e_hat_rate0 + dt * (ws[1512 + j] * innovation0)  # C1[0], G2[0]
            ws[1376 + j] = state_e_hat_rate1 + dt * (ws[1520 + j] * innovation1)  # C1[1], G2[1]
            ws[1384 + j] = state_e_hat_rate2 + dt * (ws[1528 + j] * innovation2)  # C1[2], G2[2]
            ws[1392 + j] = state_e_hat_rate3 + dt * (ws[1536 + j] * innovation3)  # C1[3], G2[3]
            ws[1400 + j] = state_e_hat_rate4 + dt * (ws[1544 + j] * innovation4)  # C1[4], G2[4]
            ws[1408 + j] = state_e_hat_rate5 + dt * (ws[1552 + j] * innovation5)  # C1[5], G2[5]
        elif controller == MODEL_BASED:
            state_e_hat0 = ws[1320 + j]  # C0[0]
            state_e_hat1 = ws[1328 + j]  # C0[1]
            state_e_hat2 = ws[1336 + j]  # C0[2]
            state_e_hat3 = ws[1344 + j]  # C0[3]
            state_e_hat4 = ws[1352 + j]  # C0[4]
            state_e_hat5 = ws[1360 + j]  # C0[5]
            state_e_hat_rate0 = ws[1368 + j]  # C1[0]
            state_e_hat_rate1 = ws[1376 + j]  # C1[1]
            state_e_hat_rate2 = ws[1384 + j]  # C1[2]
            state_e_hat_rate3 = ws[1392 + j]  # C1[3]
            state_e_hat_rate4 = ws[1400 + j]  # C1[4]
            state_e_hat_rate5 = ws[1408 + j]  # C1[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = ws[1416 + j] * state_e_hat0 + ws[1464 + j] * state_e_hat_rate0 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 0]  # G0[0], G1[0]
            command1 = ws[1424 + j] * state_e_hat1 + ws[1472 + j] * state_e_hat_rate1 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 1]  # G0[1], G1[1]
            command2 = ws[1432 + j] * state_e_hat2 + ws[1480 + j] * state_e_hat_rate2 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 2]  # G0[2], G1[2]
            command3 = ws[1440 + j] * state_e_hat3 + ws[1488 + j] * state_e_hat_rate3 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 3]  # G0[3], G1[3]
            command4 = ws[1448 + j] * state_e_hat4 + ws[1496 + j] * state_e_hat_rate4 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 4]  # G0[4], G1[4]
            command5 = ws[1456 + j] * state_e_hat5 + ws[1504 + j] * state_e_hat_rate5 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 5]  # G0[5], G1[5]
            ws[1320 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[1560 + j] * innovation0)  # C0[0], G3[0]
            ws[1328 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[1568 + j] * innovation1)  # C0[1], G3[1]
            ws[1336 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[1576 + j] * innovation2)  # C0[2], G3[2]
            ws[1344 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[1584 + j] * innovation3)  # C0[3], G3[3]
            ws[1352 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[1592 + j] * innovation4)  # C0[4], G3[4]
            ws[1360 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[1600 + j] * innovation5)  # C0[5], G3[5]
            ws[1368 + j] = state_e_hat_rate0 + dt * (ws[1512 + j] * innovation0)  # C1[0], G2[0]
            ws[1376 + j] = state_e_hat_rate1 + dt * (ws[1520 + j] * innovation1)  # C1[1], G2[1]
            ws[1384 + j] = state_e_hat_rate2 + dt * (ws[1528 + j] * innovation2)  # C1[2], G2[2]
            ws[1392 + j] = state_e_hat_rate3 + dt * (ws[1536 + j] * innovation3)  # C1[3], G2[3]
            ws[1400 + j] = state_e_hat_rate4 + dt * (ws[1544 + j] * innovation4)  # C1[4], G2[4]
            ws[1408 + j] = state_e_hat_rate5 + dt * (ws[1552 + j] * innovation5)  # C1[5], G2[5]
        elif controller == COMPUTED_TORQUE:
            state_e_hat0 = ws[1320 + j]  # C0[0]
            state_e_hat1 = ws[1328 + j]  # C0[1]
            state_e_hat2 = ws[1336 + j]  # C0[2]
            state_e_hat3 = ws[1344 + j]  # C0[3]
            state_e_hat4 = ws[1352 + j]  # C0[4]
            state_e_hat5 = ws[1360 + j]  # C0[5]
            state_e_hat_rate0 = ws[1368 + j]  # C1[0]
            state_e_hat_rate1 = ws[1376 + j]  # C1[1]
            state_e_hat_rate2 = ws[1384 + j]  # C1[2]
            state_e_hat_rate3 = ws[1392 + j]  # C1[3]
            state_e_hat_rate4 = ws[1400 + j]  # C1[4]
            state_e_hat_rate5 = ws[1408 + j]  # C1[5]
            acceleration0 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 0] + ws[1464 + j] * state_e_hat_rate0 + ws[1416 + j] * state_e_hat0  # G1[0], G0[0]
            acceleration1 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 1] + ws[1472 + j] * state_e_hat_rate1 + ws[1424 + j] * state_e_hat1  # G1[1], G0[1]
            acceleration2 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 2] + ws[1480 + j] * state_e_hat_rate2 + ws[1432 + j] * state_e_hat2  # G1[2], G0[2]
            acceleration3 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 3] + ws[1488 + j] * state_e_hat_rate3 + ws[1440 + j] * state_e_hat3  # G1[3], G0[3]
            acceleration4 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 4] + ws[1496 + j] * state_e_hat_rate4 + ws[1448 + j] * state_e_hat4  # G1[4], G0[4]
            acceleration5 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 5] + ws[1504 + j] * state_e_hat_rate5 + ws[1456 + j] * state_e_hat5  # G1[5], G0[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 0]
            command1 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 1]
            command2 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 2]
            command3 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 3]
            command4 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 4]
            command5 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 5]
            ws[1320 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[1560 + j] * innovation0)  # C0[0], G3[0]
            ws[1328 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[1568 + j] * innovation1)  # C0[1], G3[1]
            ws[1336 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[1576 + j] * innovation2)  # C0[2], G3[2]
            ws[1344 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[1584 + j] * innovation3)  # C0[3], G3[3]
            ws[1352 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[1592 + j] * innovation4)  # C0[4], G3[4]
            ws[1360 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[1600 + j] * innovation5)  # C0[5], G3[5]
            ws[1368 + j] = state_e_hat_rate0 + dt * (ws[1512 + j] * innovation0)  # C1[0], G2[0]
            ws[1376 + j] = state_e_hat_rate1 + dt * (ws[1520 + j] * innovation1)  # C1[1], G2[1]
            ws[1384 + j] = state_e_hat_rate2 + dt * (ws[1528 + j] * innovation2)  # C1[2], G2[2]
            ws[1392 + j] = state_e_hat_rate3 + dt * (ws[1536 + j] * innovation3)  # C1[3], G2[3]
            ws[1400 + j] = state_e_hat_rate4 + dt * (ws[1544 + j] * innovation4)  # C1[4], G2[4]
            ws[1408 + j] = state_e_hat_rate5 + dt * (ws[1552 + j] * innovation5)  # C1[5], G2[5]
        tau_max = ws[2024 + j]  # P[35]
        lag = ws[2032 + j]  # P[36]
        if lag != 0.0:
            if k != 0:
                command0 = lag * ws[1224 + j] + (1.0 - lag) * command0  # LAG[0]
            ws[1224 + j] = command0  # LAG[0]
            if k != 0:
                command1 = lag * ws[1232 + j] + (1.0 - lag) * command1  # LAG[1]
            ws[1232 + j] = command1  # LAG[1]
            if k != 0:
                command2 = lag * ws[1240 + j] + (1.0 - lag) * command2  # LAG[2]
            ws[1240 + j] = command2  # LAG[2]
            if k != 0:
                command3 = lag * ws[1248 + j] + (1.0 - lag) * command3  # LAG[3]
            ws[1248 + j] = command3  # LAG[3]
            if k != 0:
                command4 = lag * ws[1256 + j] + (1.0 - lag) * command4  # LAG[4]
            ws[1256 + j] = command4  # LAG[4]
            if k != 0:
                command5 = lag * ws[1264 + j] + (1.0 - lag) * command5  # LAG[5]
            ws[1264 + j] = command5  # LAG[5]
        tau0 = _clip(command0, tau_max)
        ws[1176 + j] = tau0  # TAU[0]
        ws[1624 + j] = _nan_max(ws[1624 + j], abs(tau0))  # PEAK[0], PEAK[0]
        ws[1672 + j] = ws[1672 + j] + tau0 * tau0  # TSQ[0], TSQ[0]
        ws[1272 + j] = psi0  # PSI[0]
        tau1 = _clip(command1, tau_max)
        ws[1184 + j] = tau1  # TAU[1]
        ws[1632 + j] = _nan_max(ws[1632 + j], abs(tau1))  # PEAK[1], PEAK[1]
        ws[1680 + j] = ws[1680 + j] + tau1 * tau1  # TSQ[1], TSQ[1]
        ws[1280 + j] = psi1  # PSI[1]
        tau2 = _clip(command2, tau_max)
        ws[1192 + j] = tau2  # TAU[2]
        ws[1640 + j] = _nan_max(ws[1640 + j], abs(tau2))  # PEAK[2], PEAK[2]
        ws[1688 + j] = ws[1688 + j] + tau2 * tau2  # TSQ[2], TSQ[2]
        ws[1288 + j] = psi2  # PSI[2]
        tau3 = _clip(command3, tau_max)
        ws[1200 + j] = tau3  # TAU[3]
        ws[1648 + j] = _nan_max(ws[1648 + j], abs(tau3))  # PEAK[3], PEAK[3]
        ws[1696 + j] = ws[1696 + j] + tau3 * tau3  # TSQ[3], TSQ[3]
        ws[1296 + j] = psi3  # PSI[3]
        tau4 = _clip(command4, tau_max)
        ws[1208 + j] = tau4  # TAU[4]
        ws[1656 + j] = _nan_max(ws[1656 + j], abs(tau4))  # PEAK[4], PEAK[4]
        ws[1704 + j] = ws[1704 + j] + tau4 * tau4  # TSQ[4], TSQ[4]
        ws[1304 + j] = psi4  # PSI[4]
        tau5 = _clip(command5, tau_max)
        ws[1216 + j] = tau5  # TAU[5]
        ws[1664 + j] = _nan_max(ws[1664 + j], abs(tau5))  # PEAK[5], PEAK[5]
        ws[1712 + j] = ws[1712 + j] + tau5 * tau5  # TSQ[5], TSQ[5]
        ws[1312 + j] = psi5  # PSI[5]
        if abs(command0) > tau_max or abs(command1) > tau_max or abs(command2) > tau_max or abs(command3) > tau_max or abs(command4) > tau_max or abs(command5) > tau_max:
            ws[1736 + j] = ws[1736 + j] + 1.0  # SAT, SAT
        if record and start + j < n:
            rec_X[k, start + j, 0] = ws[0 + j]  # X[0]
            rec_psi[k, start + j, 0] = psi0
            rec_tau[k, start + j, 0] = tau0
            rec_measured[k, start + j, 0] = m0
            rec_X[k, start + j, 1] = ws[8 + j]  # X[1]
            rec_psi[k, start + j, 1] = psi1
            rec_tau[k, start + j, 1] = tau1
            rec_measured[k, start + j, 1] = m1
            rec_X[k, start + j, 2] = ws[16 + j]  # X[2]
            rec_psi[k, start + j, 2] = psi2
            rec_tau[k, start + j, 2] = tau2
            rec_measured[k, start + j, 2] = m2
            rec_X[k, start + j, 3] = ws[24 + j]  # X[3]
            rec_psi[k, start + j, 3] = psi3
            rec_tau[k, start + j, 3] = tau3
            rec_measured[k, start + j, 3] = m3
            rec_X[k, start + j, 4] = ws[32 + j]  # X[4]
            rec_psi[k, start + j, 4] = psi4
            rec_tau[k, start + j, 4] = tau4
            rec_measured[k, start + j, 4] = m4
            rec_X[k, start + j, 5] = ws[40 + j]  # X[5]
            rec_psi[k, start + j, 5] = psi5
            rec_tau[k, start + j, 5] = tau5
            rec_measured[k, start + j, 5] = m5
    return alive, died


@njit(cache=True, error_model="numpy")
def _block(ws, scenarios, history, start, n, lane_scenario, p, table, controller, dt, gains, tracks, record,
           rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq,
           saturated):
    """The closed loop of lanes start…min(start + 8, n) - 1 over all K samples, a block of 8 lanes.

    The lanes past n are padding: copies of lane n - 1, computed and discarded, so that every
    pass runs over full blocks and a lane's bits never depend on its neighbours. scenarios: (8,)
    filled here with the block's lane -> scenario map; history: the block's delay line. The Coulomb
    pass runs only in a block with a lane that has Coulomb friction.
    """
    K = tracks.shape[1]
    friction = False
    for j in range(8):
        g = min(start + j, n - 1)
        s = lane_scenario[g]
        scenarios[j] = s
        for q in range(N_PARAMETERS):
            ws[(W_P + q) * 8 + j] = p[s, q]
        if p[s, P_COULOMB] != 0.0:
            friction = True
        for a in range(6):
            ws[(W_X + a) * 8 + j] = tracks[s, 0, X_REF, a]
            ws[(W_V + a) * 8 + j] = tracks[s, 0, XD_REF, a]
            ws[(W_XS + a) * 8 + j] = tracks[s, 0, X_REF, a]
            ws[(W_VS + a) * 8 + j] = tracks[s, 0, XD_REF, a]
            ws[(W_PSI + a) * 8 + j] = tracks[s, 0, PSI_REF, a]
            ws[(W_TAU + a) * 8 + j] = 0.0
            ws[(W_LAG + a) * 8 + j] = 0.0
            ws[(W_C0 + a) * 8 + j] = 0.0
            ws[(W_C1 + a) * 8 + j] = 0.0
            ws[(W_PEAK + a) * 8 + j] = 0.0
            ws[(W_TSQ + a) * 8 + j] = 0.0
            ws[(W_G0 + a) * 8 + j] = gains[0, g, a]
            ws[(W_G1 + a) * 8 + j] = gains[1, g, a]
            ws[(W_G2 + a) * 8 + j] = gains[2, g, a]
            ws[(W_G3 + a) * 8 + j] = gains[3, g, a]
        ws[W_COST * 8 + j] = 0.0
        ws[W_JSQ * 8 + j] = 0.0
        ws[W_ALIVE * 8 + j] = 1.0
        ws[W_KDIV * 8 + j] = K
        ws[W_SAT * 8 + j] = 0.0
    for k in range(K):
        _trig(ws)
        _prepare(ws)
        alive, died = _sample(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X,
                              rec_psi, rec_tau, rec_measured)
        if alive == 0 or k + 1 == K:
            break
        if died:
            # the lanes just pinned to the reference need their stage-1 kinematics anew
            _trig(ws)
            _prepare(ws)
        if friction:
            _coulomb(ws)
        _finish(ws)
        _rk(ws, 1, dt)
        for stage in range(2, 5):
            _trig(ws)
            _prepare(ws)
            if friction:
                _coulomb(ws)
            _finish(ws)
            _rk(ws, stage, dt)
    for j in range(min(8, n - start)):
        g = start + j
        cost_sum[g] = ws[W_COST * 8 + j]
        joint_sq_deg[g] = ws[W_JSQ * 8 + j]
        diverged_at[g] = int(ws[W_KDIV * 8 + j])
        saturated[g] = int(ws[W_SAT * 8 + j])
        for a in range(6):
            torque_peak[g, a] = ws[(W_PEAK + a) * 8 + j]
            torque_sq[g, a] = ws[(W_TSQ + a) * 8 + j]

@njit(cache=True, error_model="numpy")
def _pin_4(ws, j, s, k, tracks):
    """Hold a diverged lane j (of scenario s) at the reference state of sample k with zero torque: its
    numbers stay finite (no NaN, inf or subnormal slows the block down) and are never reported."""
    for a in range(6):
        ws[(W_X + a) * 4 + j] = tracks[s, k, X_REF, a]
        ws[(W_XS + a) * 4 + j] = tracks[s, k, X_REF, a]
        ws[(W_V + a) * 4 + j] = tracks[s, k, XD_REF, a]
        ws[(W_VS + a) * 4 + j] = tracks[s, k, XD_REF, a]
        ws[(W_TAU + a) * 4 + j] = 0.0

@njit(cache=True, error_model="numpy")
def _trig_4(ws):
    """cos and sin of roll, pitch, yaw of the stage pose XS into TRIG: the only libm calls of a stage."""
    for j in range(4):
        roll = ws[60 + j]  # XS[3]
        ws[144 + j] = math.cos(roll)  # TRIG[0]
        ws[148 + j] = math.sin(roll)  # TRIG[1]
        pitch = ws[64 + j]  # XS[4]
        ws[152 + j] = math.cos(pitch)  # TRIG[2]
        ws[156 + j] = math.sin(pitch)  # TRIG[3]
        yaw = ws[68 + j]  # XS[5]
        ws[160 + j] = math.cos(yaw)  # TRIG[4]
        ws[164 + j] = math.sin(yaw)  # TRIG[5]


@njit(cache=True, error_model="numpy")
def _prepare_4(ws):
    """Leg kinematics, mass matrix (Cholesky factor) and bias at the stage state (XS, VS).

    Everything of M_v (O'', α) = G - h + J_vᵀ (τ - b ψ') that does not depend on τ: CPS, SPS,
    MARGIN, RHO2, JV, T0, RHS0, CHOL, CHOLINV, each lane with its own robot (rows P).
    Out-of-reach legs give NaN, never an exception.
    """
    for j in range(4):
        a_u = ws[872 + j]  # P[0]
        a_u2_minus_a_l2 = ws[876 + j]  # P[1]
        two_a_u = ws[880 + j]  # P[2]
        h0 = ws[884 + j]  # P[3]
        h1 = ws[888 + j]  # P[4]
        h2 = ws[892 + j]  # P[5]
        h3 = ws[896 + j]  # P[6]
        h4 = ws[900 + j]  # P[7]
        h5 = ws[904 + j]  # P[8]
        px0 = ws[908 + j]  # P[9]
        px1 = ws[912 + j]  # P[10]
        px2 = ws[916 + j]  # P[11]
        px3 = ws[920 + j]  # P[12]
        px4 = ws[924 + j]  # P[13]
        px5 = ws[928 + j]  # P[14]
        py0 = ws[932 + j]  # P[15]
        py1 = ws[936 + j]  # P[16]
        py2 = ws[940 + j]  # P[17]
        py3 = ws[944 + j]  # P[18]
        py4 = ws[948 + j]  # P[19]
        py5 = ws[952 + j]  # P[20]
        m_eff = ws[956 + j]  # P[21]
        Ixx = ws[960 + j]  # P[22]
        Iyy = ws[964 + j]  # P[23]
        Izz = ws[968 + j]  # P[24]
        Ixy = ws[972 + j]  # P[25]
        Ixz = ws[976 + j]  # P[26]
        Iyz = ws[980 + j]  # P[27]
        k_joint = ws[984 + j]  # P[28]
        k_half = ws[988 + j]  # P[29]
        coupling = ws[992 + j]  # P[30]
        b = ws[996 + j]  # P[31]
        gravity_force = ws[1000 + j]  # P[32]
        x = ws[48 + j]  # XS[0]
        y = ws[52 + j]  # XS[1]
        z = ws[56 + j]  # XS[2]
        vx = ws[72 + j]  # VS[0]
        vy = ws[76 + j]  # VS[1]
        vz = ws[80 + j]  # VS[2]
        roll_d = ws[84 + j]  # VS[3]
        pitch_d = ws[88 + j]  # VS[4]
        yaw_d = ws[92 + j]  # VS[5]
        cr = ws[144 + j]  # TRIG[0]
        sr = ws[148 + j]  # TRIG[1]
        cp = ws[152 + j]  # TRIG[2]
        sp = ws[156 + j]  # TRIG[3]
        cy = ws[160 + j]  # TRIG[4]
        sy = ws[164 + j]  # TRIG[5]
        # R = Rz(yaw) Ry(pitch) Rx(roll), in the operation order of sim.kinematics.rotation
        R00 = cy * cp
        R01 = cy * sp * sr - sy * cr
        R02 = cy * sp * cr + sy * sr
        R10 = sy * cp
        R11 = sy * sp * sr + cy * cr
        R12 = sy * sp * cr - cy * sr
        R20 = -sp
        R21 = cp * sr
        R22 = cp * cr
        # angular velocity ω = E θ'
        omx = cy * cp * roll_d + (-sy) * pitch_d
        omy = sy * cp * roll_d + cy * pitch_d
        omz = (-sp) * roll_d + yaw_d
        # leg 1: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_0 = R00 * px0 + R01 * py0
        ry_0 = R10 * px0 + R11 * py0
        rz_0 = R20 * px0 + R21 * py0
        dx_0 = x + rx_0
        dy_0 = y + ry_0
        dz_0 = (z + rz_0) - h0
        rho2_0 = dx_0 * dx_0 + dy_0 * dy_0
        c_0 = (rho2_0 + dz_0 * dz_0 + a_u2_minus_a_l2) / two_a_u
        margin_0 = rho2_0 - c_0 * c_0
        root_0 = math.sqrt(margin_0)
        cps_0 = (dx_0 * c_0 - dy_0 * root_0) / rho2_0
        sps_0 = (dy_0 * c_0 + dx_0 * root_0) / rho2_0
        ws[168 + j] = cps_0  # CPS[0]
        ws[192 + j] = sps_0  # SPS[0]
        ws[216 + j] = margin_0  # MARGIN[0]
        ws[240 + j] = rho2_0  # RHO2[0]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_0 = a_u * cps_0
        uhy_0 = a_u * sps_0
        wx_0 = -uhy_0
        wy_0 = uhx_0
        lx_0 = dx_0 - uhx_0
        ly_0 = dy_0 - uhy_0
        lz_0 = dz_0
        ilw_0 = 1.0 / (lx_0 * wx_0 + ly_0 * wy_0)
        # row of J_v: [l, r × l] / (l · w)
        J0_0 = lx_0 * ilw_0
        J1_0 = ly_0 * ilw_0
        J2_0 = lz_0 * ilw_0
        J3_0 = (ry_0 * lz_0 - rz_0 * ly_0) * ilw_0
        J4_0 = (rz_0 * lx_0 - rx_0 * lz_0) * ilw_0
        J5_0 = (rx_0 * ly_0 - ry_0 * lx_0) * ilw_0
        ws[288 + j] = J0_0  # JV[0]
        ws[292 + j] = J1_0  # JV[1]
        ws[296 + j] = J2_0  # JV[2]
        ws[300 + j] = J3_0  # JV[3]
        ws[304 + j] = J4_0  # JV[4]
        ws[308 + j] = J5_0  # JV[5]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_0 = k_half * J0_0 + coupling * wx_0
        Q1_0 = k_half * J1_0 + coupling * wy_0
        Q2_0 = k_half * J2_0
        Q3_0 = k_half * J3_0 - coupling * (rz_0 * wy_0)
        Q4_0 = k_half * J4_0 + coupling * (rz_0 * wx_0)
        Q5_0 = k_half * J5_0 + coupling * (rx_0 * wy_0 - ry_0 * wx_0)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_0 = omy * rz_0 - omz * ry_0
        oy_0 = omz * rx_0 - omx * rz_0
        oz_0 = omx * ry_0 - omy * rx_0
        sdx_0 = vx + ox_0
        sdy_0 = vy + oy_0
        sdz_0 = vz + oz_0
        psid_0 = (lx_0 * sdx_0 + ly_0 * sdy_0 + lz_0 * sdz_0) * ilw_0
        ws[264 + j] = psid_0  # PSID[0]
        ldx_0 = sdx_0 - wx_0 * psid_0
        ldy_0 = sdy_0 - wy_0 * psid_0
        ldz_0 = sdz_0
        ax_0 = omy * oz_0 - omz * oy_0
        ay_0 = omz * ox_0 - omx * oz_0
        az_0 = omx * oy_0 - omy * ox_0
        psid2_0 = psid_0 * psid_0
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_0 = (lx_0 * ax_0 + ly_0 * ay_0 + lz_0 * az_0 + (lx_0 * uhx_0 + ly_0 * uhy_0) * psid2_0 + (ldx_0 * ldx_0 + ldy_0 * ldy_0 + ldz_0 * ldz_0)) * ilw_0
        aux_0 = wx_0 * cc_0 - uhx_0 * psid2_0
        auy_0 = wy_0 * cc_0 - uhy_0 * psid2_0
        ws[432 + j] = -(b * psid_0) - (k_joint * cc_0 + coupling * (wx_0 * ax_0 + wy_0 * ay_0))  # T0[0]
        # leg 2: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_1 = R00 * px1 + R01 * py1
        ry_1 = R10 * px1 + R11 * py1
        rz_1 = R20 * px1 + R21 * py1
        dx_1 = x + rx_1
        dy_1 = y + ry_1
        dz_1 = (z + rz_1) - h1
        rho2_1 = dx_1 * dx_1 + dy_1 * dy_1
        c_1 = (rho2_1 + dz_1 * dz_1 + a_u2_minus_a_l2) / two_a_u
        margin_1 = rho2_1 - c_1 * c_1
        root_1 = math.sqrt(margin_1)
        cps_1 = (dx_1 * c_1 - dy_1 * root_1) / rho2_1
        sps_1 = (dy_1 * c_1 + dx_1 * root_1) / rho2_1
        ws[172 + j] = cps_1  # CPS[1]
        ws[196 + j] = sps_1  # SPS[1]
        ws[220 + j] = margin_1  # MARGIN[1]
        ws[244 + j] = rho2_1  # RHO2[1]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_1 = a_u * cps_1
        uhy_1 = a_u * sps_1
        wx_1 = -uhy_1
        wy_1 = uhx_1
        lx_1 = dx_1 - uhx_1
        ly_1 = dy_1 - uhy_1
        lz_1 = dz_1
        ilw_1 = 1.0 / (lx_1 * wx_1 + ly_1 * wy_1)
        # row of J_v: [l, r × l] / (l · w)
        J0_1 = lx_1 * ilw_1
        J1_1 = ly_1 * ilw_1
        J2_1 = lz_1 * ilw_1
        J3_1 = (ry_1 * lz_1 - rz_1 * ly_1) * ilw_1
        J4_1 = (rz_1 * lx_1 - rx_1 * lz_1) * ilw_1
        J5_1 = (rx_1 * ly_1 - ry_1 * lx_1) * ilw_1
        ws[312 + j] = J0_1  # JV[6]
        ws[316 + j] = J1_1  # JV[7]
        ws[320 + j] = J2_1  # JV[8]
        ws[324 + j] = J3_1  # JV[9]
        ws[328 + j] = J4_1  # JV[10]
        ws[332 + j] = J5_1  # JV[11]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_1 = k_half * J0_1 + coupling * wx_1
        Q1_1 = k_half * J1_1 + coupling * wy_1
        Q2_1 = k_half * J2_1
        Q3_1 = k_half * J3_1 - coupling * (rz_1 * wy_1)
        Q4_1 = k_half * J4_1 + coupling * (rz_1 * wx_1)
        Q5_1 = k_half * J5_1 + coupling * (rx_1 * wy_1 - ry_1 * wx_1)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_1 = omy * rz_1 - omz * ry_1
        oy_1 = omz * rx_1 - omx * rz_1
        oz_1 = omx * ry_1 - omy * rx_1
        sdx_1 = vx + ox_1
        sdy_1 = vy + oy_1
        sdz_1 = vz + oz_1
        psid_1 = (lx_1 * sdx_1 + ly_1 * sdy_1 + lz_1 * sdz_1) * ilw_1
        ws[268 + j] = psid_1  # PSID[1]
        ldx_1 = sdx_1 - wx_1 * psid_1
        ldy_1 = sdy_1 - wy_1 * psid_1
        ldz_1 = sdz_1
        ax_1 = omy * oz_1 - omz * oy_1
        ay_1 = omz * ox_1 - omx * oz_1
        az_1 = omx * oy_1 - omy * ox_1
        psid2_1 = psid_1 * psid_1
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_1 = (lx_1 * ax_1 + ly_1 * ay_1 + lz_1 * az_1 + (lx_1 * uhx_1 + ly_1 * uhy_1) * psid2_1 + (ldx_1 * ldx_1 + ldy_1 * ldy_1 + ldz_1 * ldz_1)) * ilw_1
        aux_1 = wx_1 * cc_1 - uhx_1 * psid2_1
        auy_1 = wy_1 * cc_1 - uhy_1 * psid2_1
        ws[436 + j] = -(b * psid_1) - (k_joint * cc_1 + coupling * (wx_1 * ax_1 + wy_1 * ay_1))  # T0[1]
        # leg 3: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_2 = R00 * px2 + R01 * py2
        ry_2 = R10 * px2 + R11 * py2
        rz_2 = R20 * px2 + R21 * py2
        dx_2 = x + rx_2
        dy_2 = y + ry_2
        dz_2 = (z + rz_2) - h2
        rho2_2 = dx_2 * dx_2 + dy_2 * dy_2
        c_2 = (rho2_2 + dz_2 * dz_2 + a_u2_minus_a_l2) / two_a_u
        margin_2 = rho2_2 - c_2 * c_2
        root_2 = math.sqrt(margin_2)
        cps_2 = (dx_2 * c_2 - dy_2 * root_2) / rho2_2
        sps_2 = (dy_2 * c_2 + dx_2 * root_2) / rho2_2
        ws[176 + j] = cps_2  # CPS[2]
        ws[200 + j] = sps_2  # SPS[2]
        ws[224 + j] = margin_2  # MARGIN[2]
        ws[248 + j] = rho2_2  # RHO2[2]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_2 = a_u * cps_2
        uhy_2 = a_u * sps_2
        wx_2 = -uhy_2
        wy_2 = uhx_2
        lx_2 = dx_2 - uhx_2
        ly_2 = dy_2 - uhy_2
        lz_2 = dz_2
        ilw_2 = 1.0 / (lx_2 * wx_2 + ly_2 * wy_2)
        # row of J_v: [l, r × l] / (l · w)
        J0_2 = lx_2 * ilw_2
        J1_2 = ly_2 * ilw_2
        J2_2 = lz_2 * ilw_2
        J3_2 = (ry_2 * lz_2 - rz_2 * ly_2) * ilw_2
        J4_2 = (rz_2 * lx_2 - rx_2 * lz_2) * ilw_2
        J5_2 = (rx_2 * ly_2 - ry_2 * lx_2) * ilw_2
        ws[336 + j] = J0_2  # JV[12]
        ws[340 + j] = J1_2  # JV[13]
        ws[344 + j] = J2_2  # JV[14]
        ws[348 + j] = J3_2  # JV[15]
        ws[352 + j] = J4_2  # JV[16]
        ws[356 + j] = J5_2  # JV[17]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_2 = k_half * J0_2 + coupling * wx_2
        Q1_2 = k_half * J1_2 + coupling * wy_2
        Q2_2 = k_half * J2_2
        Q3_2 = k_half * J3_2 - coupling * (rz_2 * wy_2)
        Q4_2 = k_half * J4_2 + coupling * (rz_2 * wx_2)
        Q5_2 = k_half * J5_2 + coupling * (rx_2 * wy_2 - ry_2 * wx_2)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_2 = omy * rz_2 - omz * ry_2
        oy_2 = omz * rx_2 - omx * rz_2
        oz_2 = omx * ry_2 - omy * rx_2
        sdx_2 = vx + ox_2
        sdy_2 = vy + oy_2
        sdz_2 = vz + oz_2
        psid_2 = (lx_2 * sdx_2 + ly_2 * sdy_2 + lz_2 * sdz_2) * ilw_2
        ws[272 + j] = psid_2  # PSID[2]
        ldx_2 = sdx_2 - wx_2 * psid_2
        ldy_2 = sdy_2 - wy_2 * psid_2
        ldz_2 = sdz_2
        ax_2 = omy * oz_2 - omz * oy_2
        ay_2 = omz * ox_2 - omx * oz_2
        az_2 = omx * oy_2 - omy * ox_2
        psid2_2 = psid_2 * psid_2
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_2 = (lx_2 * ax_2 + ly_2 * ay_2 + lz_2 * az_2 + (lx_2 * uhx_2 + ly_2 * uhy_2) * psid2_2 + (ldx_2 * ldx_2 + ldy_2 * ldy_2 + ldz_2 * ldz_2)) * ilw_2
        aux_2 = wx_2 * cc_2 - uhx_2 * psid2_2
        auy_2 = wy_2 * cc_2 - uhy_2 * psid2_2
        ws[440 + j] = -(b * psid_2) - (k_joint * cc_2 + coupling * (wx_2 * ax_2 + wy_2 * ay_2))  # T0[2]
        # leg 4: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_3 = R00 * px3 + R01 * py3
        ry_3 = R10 * px3 + R11 * py3
        rz_3 = R20 * px3 + R21 * py3
        dx_3 = x + rx_3
        dy_3 = y + ry_3
        dz_3 = (z + rz_3) - h3
        rho2_3 = dx_3 * dx_3 + dy_3 * dy_3
        c_3 = (rho2_3 + dz_3 * dz_3 + a_u2_minus_a_l2) / two_a_u
        margin_3 = rho2_3 - c_3 * c_3
        root_3 = math.sqrt(margin_3)
        cps_3 = (dx_3 * c_3 - dy_3 * root_3) / rho2_3
        sps_3 = (dy_3 * c_3 + dx_3 * root_3) / rho2_3
        ws[180 + j] = cps_3  # CPS[3]
        ws[204 + j] = sps_3  # SPS[3]
        ws[228 + j] = margin_3  # MARGIN[3]
        ws[252 + j] = rho2_3  # RHO2[3]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_3 = a_u * cps_3
        uhy_3 = a_u * sps_3
        wx_3 = -uhy_3
        wy_3 = uhx_3
        lx_3 = dx_3 - uhx_3
        ly_3 = dy_3 - uhy_3
        lz_3 = dz_3
        ilw_3 = 1.0 / (lx_3 * wx_3 + ly_3 * wy_3)
        # row of J_v: [l, r × l] / (l · w)
        J0_3 = lx_3 * ilw_3
        J1_3 = ly_3 * ilw_3
        J2_3 = lz_3 * ilw_3
        J3_3 = (ry_3 * lz_3 - rz_3 * ly_3) * ilw_3
        J4_3 = (rz_3 * lx_3 - rx_3 * lz_3) * ilw_3
        J5_3 = (rx_3 * ly_3 - ry_3 * lx_3) * ilw_3
        ws[360 + j] = J0_3  # JV[18]
        ws[364 + j] = J1_3  # JV[19]
        ws[368 + j] = J2_3  # JV[20]
        ws[372 + j] = J3_3  # JV[21]
        ws[376 + j] = J4_3  # JV[22]
        ws[380 + j] = J5_3  # JV[23]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_3 = k_half * J0_3 + coupling * wx_3
        Q1_3 = k_half * J1_3 + coupling * wy_3
        Q2_3 = k_half * J2_3
        Q3_3 = k_half * J3_3 - coupling * (rz_3 * wy_3)
        Q4_3 = k_half * J4_3 + coupling * (rz_3 * wx_3)
        Q5_3 = k_half * J5_3 + coupling * (rx_3 * wy_3 - ry_3 * wx_3)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_3 = omy * rz_3 - omz * ry_3
        oy_3 = omz * rx_3 - omx * rz_3
        oz_3 = omx * ry_3 - omy * rx_3
        sdx_3 = vx + ox_3
        sdy_3 = vy + oy_3
        sdz_3 = vz + oz_3
        psid_3 = (lx_3 * sdx_3 + ly_3 * sdy_3 + lz_3 * sdz_3) * ilw_3
        ws[276 + j] = psid_3  # PSID[3]
        ldx_3 = sdx_3 - wx_3 * psid_3
        ldy_3 = sdy_3 - wy_3 * psid_3
        ldz_3 = sdz_3
        ax_3 = omy * oz_3 - omz * oy_3
        ay_3 = omz * ox_3 - omx * oz_3
        az_3 = omx * oy_3 - omy * ox_3
        psid2_3 = psid_3 * psid_3
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_3 = (lx_3 * ax_3 + ly_3 * ay_3 + lz_3 * az_3 + (lx_3 * uhx_3 + ly_3 * uhy_3) * psid2_3 + (ldx_3 * ldx_3 + ldy_3 * ldy_3 + ldz_3 * ldz_3)) * ilw_3
        aux_3 = wx_3 * cc_3 - uhx_3 * psid2_3
        auy_3 = wy_3 * cc_3 - uhy_3 * psid2_3
        ws[444 + j] = -(b * psid_3) - (k_joint * cc_3 + coupling * (wx_3 * ax_3 + wy_3 * ay_3))  # T0[3]
        # leg 5: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_4 = R00 * px4 + R01 * py4
        ry_4 = R10 * px4 + R11 * py4
        rz_4 = R20 * px4 + R21 * py4
        dx_4 = x + rx_4
        dy_4 = y + ry_4
        dz_4 = (z + rz_4) - h4
        rho2_4 = dx_4 * dx_4 + dy_4 * dy_4
        c_4 = (rho2_4 + dz_4 * dz_4 + a_u2_minus_a_l2) / two_a_u
        margin_4 = rho2_4 - c_4 * c_4
        root_4 = math.sqrt(margin_4)
        cps_4 = (dx_4 * c_4 - dy_4 * root_4) / rho2_4
        sps_4 = (dy_4 * c_4 + dx_4 * root_4) / rho2_4
        ws[184 + j] = cps_4  # CPS[4]
        ws[208 + j] = sps_4  # SPS[4]
        ws[232 + j] = margin_4  # MARGIN[4]
        ws[256 + j] = rho2_4  # RHO2[4]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_4 = a_u * cps_4
        uhy_4 = a_u * sps_4
        wx_4 = -uhy_4
        wy_4 = uhx_4
        lx_4 = dx_4 - uhx_4
        ly_4 = dy_4 - uhy_4
        lz_4 = dz_4
        ilw_4 = 1.0 / (lx_4 * wx_4 + ly_4 * wy_4)
        # row of J_v: [l, r × l] / (l · w)
        J0_4 = lx_4 * ilw_4
        J1_4 = ly_4 * ilw_4
        J2_4 = lz_4 * ilw_4
        J3_4 = (ry_4 * lz_4 - rz_4 * ly_4) * ilw_4
        J4_4 = (rz_4 * lx_4 - rx_4 * lz_4) * ilw_4
        J5_4 = (rx_4 * ly_4 - ry_4 * lx_4) * ilw_4
        ws[384 + j] = J0_4  # JV[24]
        ws[388 + j] = J1_4  # JV[25]
        ws[392 + j] = J2_4  # JV[26]
        ws[396 + j] = J3_4  # JV[27]
        ws[400 + j] = J4_4  # JV[28]
        ws[404 + j] = J5_4  # JV[29]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_4 = k_half * J0_4 + coupling * wx_4
        Q1_4 = k_half * J1_4 + coupling * wy_4
        Q2_4 = k_half * J2_4
        Q3_4 = k_half * J3_4 - coupling * (rz_4 * wy_4)
        Q4_4 = k_half * J4_4 + coupling * (rz_4 * wx_4)
        Q5_4 = k_half * J5_4 + coupling * (rx_4 * wy_4 - ry_4 * wx_4)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_4 = omy * rz_4 - omz * ry_4
        oy_4 = omz * rx_4 - omx * rz_4
        oz_4 = omx * ry_4 - omy * rx_4
        sdx_4 = vx + ox_4
        sdy_4 = vy + oy_4
        sdz_4 = vz + oz_4
        psid_4 = (lx_4 * sdx_4 + ly_4 * sdy_4 + lz_4 * sdz_4) * ilw_4
        ws[280 + j] = psid_4  # PSID[4]
        ldx_4 = sdx_4 - wx_4 * psid_4
        ldy_4 = sdy_4 - wy_4 * psid_4
        ldz_4 = sdz_4
        ax_4 = omy * oz_4 - omz * oy_4
        ay_4 = omz * ox_4 - omx * oz_4
        az_4 = omx * oy_4 - omy * ox_4
        psid2_4 = psid_4 * psid_4
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_4 = (lx_4 * ax_4 + ly_4 * ay_4 + lz_4 * az_4 + (lx_4 * uhx_4 + ly_4 * uhy_4) * psid2_4 + (ldx_4 * ldx_4 + ldy_4 * ldy_4 + ldz_4 * ldz_4)) * ilw_4
        aux_4 = wx_4 * cc_4 - uhx_4 * psid2_4
        auy_4 = wy_4 * cc_4 - uhy_4 * psid2_4
        ws[448 + j] = -(b * psid_4) - (k_joint * cc_4 + coupling * (wx_4 * ax_4 + wy_4 * ay_4))  # T0[4]
        # leg 6: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {P} is 0
        rx_5 = R00 * px5 + R01 * py5
        ry_5 = R10 * px5 + R11 * py5
        rz_5 = R20 * px5 + R21 * py5
        dx_5 = x + rx_5
        dy_5 = y + ry_5
        dz_5 = (z + rz_5) - h5
        rho2_5 = dx_5 * dx_5 + dy_5 * dy_5
        c_5 = (rho2_5 + dz_5 * dz_5 + a_u2_minus_a_l2) / two_a_u
        margin_5 = rho2_5 - c_5 * c_5
        root_5 = math.sqrt(margin_5)
        cps_5 = (dx_5 * c_5 - dy_5 * root_5) / rho2_5
        sps_5 = (dy_5 * c_5 + dx_5 * root_5) / rho2_5
        ws[188 + j] = cps_5  # CPS[5]
        ws[212 + j] = sps_5  # SPS[5]
        ws[236 + j] = margin_5  # MARGIN[5]
        ws[260 + j] = rho2_5  # RHO2[5]
        # U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U
        uhx_5 = a_u * cps_5
        uhy_5 = a_u * sps_5
        wx_5 = -uhy_5
        wy_5 = uhx_5
        lx_5 = dx_5 - uhx_5
        ly_5 = dy_5 - uhy_5
        lz_5 = dz_5
        ilw_5 = 1.0 / (lx_5 * wx_5 + ly_5 * wy_5)
        # row of J_v: [l, r × l] / (l · w)
        J0_5 = lx_5 * ilw_5
        J1_5 = ly_5 * ilw_5
        J2_5 = lz_5 * ilw_5
        J3_5 = (ry_5 * lz_5 - rz_5 * ly_5) * ilw_5
        J4_5 = (rz_5 * lx_5 - rx_5 * lz_5) * ilw_5
        J5_5 = (rx_5 * ly_5 - ry_5 * lx_5) * ilw_5
        ws[408 + j] = J0_5  # JV[30]
        ws[412 + j] = J1_5  # JV[31]
        ws[416 + j] = J2_5  # JV[32]
        ws[420 + j] = J3_5  # JV[33]
        ws[424 + j] = J4_5  # JV[34]
        ws[428 + j] = J5_5  # JV[35]
        # Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M
        Q0_5 = k_half * J0_5 + coupling * wx_5
        Q1_5 = k_half * J1_5 + coupling * wy_5
        Q2_5 = k_half * J2_5
        Q3_5 = k_half * J3_5 - coupling * (rz_5 * wy_5)
        Q4_5 = k_half * J4_5 + coupling * (rz_5 * wx_5)
        Q5_5 = k_half * J5_5 + coupling * (rx_5 * wy_5 - ry_5 * wx_5)
        # velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w
        ox_5 = omy * rz_5 - omz * ry_5
        oy_5 = omz * rx_5 - omx * rz_5
        oz_5 = omx * ry_5 - omy * rx_5
        sdx_5 = vx + ox_5
        sdy_5 = vy + oy_5
        sdz_5 = vz + oz_5
        psid_5 = (lx_5 * sdx_5 + ly_5 * sdy_5 + lz_5 * sdz_5) * ilw_5
        ws[284 + j] = psid_5  # PSID[5]
        ldx_5 = sdx_5 - wx_5 * psid_5
        ldy_5 = sdy_5 - wy_5 * psid_5
        ldz_5 = sdz_5
        ax_5 = omy * oz_5 - omz * oy_5
        ay_5 = omz * ox_5 - omx * oz_5
        az_5 = omx * oy_5 - omy * ox_5
        psid2_5 = psid_5 * psid_5
        # velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²
        cc_5 = (lx_5 * ax_5 + ly_5 * ay_5 + lz_5 * az_5 + (lx_5 * uhx_5 + ly_5 * uhy_5) * psid2_5 + (ldx_5 * ldx_5 + ldy_5 * ldy_5 + ldz_5 * ldz_5)) * ilw_5
        aux_5 = wx_5 * cc_5 - uhx_5 * psid2_5
        auy_5 = wy_5 * cc_5 - uhy_5 * psid2_5
        ws[452 + j] = -(b * psid_5) - (k_joint * cc_5 + coupling * (wx_5 * ax_5 + wy_5 * ay_5))  # T0[5]
        # platform with the six link ends folded in (Σ p_i = 0): inertia in {W}, I_w = R I Rᵀ
        T00 = R00 * Ixx + R01 * Ixy + R02 * Ixz
        T01 = R00 * Ixy + R01 * Iyy + R02 * Iyz
        T02 = R00 * Ixz + R01 * Iyz + R02 * Izz
        T10 = R10 * Ixx + R11 * Ixy + R12 * Ixz
        T11 = R10 * Ixy + R11 * Iyy + R12 * Iyz
        T12 = R10 * Ixz + R11 * Iyz + R12 * Izz
        T20 = R20 * Ixx + R21 * Ixy + R22 * Ixz
        T21 = R20 * Ixy + R21 * Iyy + R22 * Iyz
        T22 = R20 * Ixz + R21 * Iyz + R22 * Izz
        Iw00 = T00 * R00 + T01 * R01 + T02 * R02
        Iw10 = T10 * R00 + T11 * R01 + T12 * R02
        Iw11 = T10 * R10 + T11 * R11 + T12 * R12
        Iw20 = T20 * R00 + T21 * R01 + T22 * R02
        Iw21 = T20 * R10 + T21 * R11 + T22 * R12
        Iw22 = T20 * R20 + T21 * R21 + T22 * R22
        # lower triangle of M_v = blockdiag(m I, I_w) + Σ_i (J_i Q_iᵀ + Q_i J_iᵀ)
        M00 = m_eff + (J0_0 * Q0_0 + Q0_0 * J0_0) + (J0_1 * Q0_1 + Q0_1 * J0_1) + (J0_2 * Q0_2 + Q0_2 * J0_2) + (J0_3 * Q0_3 + Q0_3 * J0_3) + (J0_4 * Q0_4 + Q0_4 * J0_4) + (J0_5 * Q0_5 + Q0_5 * J0_5)
        M10 = (J1_0 * Q0_0 + Q1_0 * J0_0) + (J1_1 * Q0_1 + Q1_1 * J0_1) + (J1_2 * Q0_2 + Q1_2 * J0_2) + (J1_3 * Q0_3 + Q1_3 * J0_3) + (J1_4 * Q0_4 + Q1_4 * J0_4) + (J1_5 * Q0_5 + Q1_5 * J0_5)
        M11 = m_eff + (J1_0 * Q1_0 + Q1_0 * J1_0) + (J1_1 * Q1_1 + Q1_1 * J1_1) + (J1_2 * Q1_2 + Q1_2 * J1_2) + (J1_3 * Q1_3 + Q1_3 * J1_3) + (J1_4 * Q1_4 + Q1_4 * J1_4) + (J1_5 * Q1_5 + Q1_5 * J1_5)
        M20 = (J2_0 * Q0_0 + Q2_0 * J0_0) + (J2_1 * Q0_1 + Q2_1 * J0_1) + (J2_2 * Q0_2 + Q2_2 * J0_2) + (J2_3 * Q0_3 + Q2_3 * J0_3) + (J2_4 * Q0_4 + Q2_4 * J0_4) + (J2_5 * Q0_5 + Q2_5 * J0_5)
        M21 = (J2_0 * Q1_0 + Q2_0 * J1_0) + (J2_1 * Q1_1 + Q2_1 * J1_1) + (J2_2 * Q1_2 + Q2_2 * J1_2) + (J2_3 * Q1_3 + Q2_3 * J1_3) + (J2_4 * Q1_4 + Q2_4 * J1_4) + (J2_5 * Q1_5 + Q2_5 * J1_5)
        M22 = m_eff + (J2_0 * Q2_0 + Q2_0 * J2_0) + (J2_1 * Q2_1 + Q2_1 * J2_1) + (J2_2 * Q2_2 + Q2_2 * J2_2) + (J2_3 * Q2_3 + Q2_3 * J2_3) + (J2_4 * Q2_4 + Q2_4 * J2_4) + (J2_5 * Q2_5 + Q2_5 * J2_5)
        M30 = (J3_0 * Q0_0 + Q3_0 * J0_0) + (J3_1 * Q0_1 + Q3_1 * J0_1) + (J3_2 * Q0_2 + Q3_2 * J0_2) + (J3_3 * Q0_3 + Q3_3 * J0_3) + (J3_4 * Q0_4 + Q3_4 * J0_4) + (J3_5 * Q0_5 + Q3_5 * J0_5)
        M31 = (J3_0 * Q1_0 + Q3_0 * J1_0) + (J3_1 * Q1_1 + Q3_1 * J1_1) + (J3_2 * Q1_2 + Q3_2 * J1_2) + (J3_3 * Q1_3 + Q3_3 * J1_3) + (J3_4 * Q1_4 + Q3_4 * J1_4) + (J3_5 * Q1_5 + Q3_5 * J1_5)
        M32 = (J3_0 * Q2_0 + Q3_0 * J2_0) + (J3_1 * Q2_1 + Q3_1 * J2_1) + (J3_2 * Q2_2 + Q3_2 * J2_2) + (J3_3 * Q2_3 + Q3_3 * J2_3) + (J3_4 * Q2_4 + Q3_4 * J2_4) + (J3_5 * Q2_5 + Q3_5 * J2_5)
        M33 = Iw00 + (J3_0 * Q3_0 + Q3_0 * J3_0) + (J3_1 * Q3_1 + Q3_1 * J3_1) + (J3_2 * Q3_2 + Q3_2 * J3_2) + (J3_3 * Q3_3 + Q3_3 * J3_3) + (J3_4 * Q3_4 + Q3_4 * J3_4) + (J3_5 * Q3_5 + Q3_5 * J3_5)
        M40 = (J4_0 * Q0_0 + Q4_0 * J0_0) + (J4_1 * Q0_1 + Q4_1 * J0_1) + (J4_2 * Q0_2 + Q4_2 * J0_2) + (J4_3 * Q0_3 + Q4_3 * J0_3) + (J4_4 * Q0_4 + Q4_4 * J0_4) + (J4_5 * Q0_5 + Q4_5 * J0_5)
        M41 = (J4_0 * Q1_0 + Q4_0 * J1_0) + (J4_1 * Q1_1 + Q4_1 * J1_1) + (J4_2 * Q1_2 + Q4_2 * J1_2) + (J4_3 * Q1_3 + Q4_3 * J1_3) + (J4_4 * Q1_4 + Q4_4 * J1_4) + (J4_5 * Q1_5 + Q4_5 * J1_5)
        M42 = (J4_0 * Q2_0 + Q4_0 * J2_0) + (J4_1 * Q2_1 + Q4_1 * J2_1) + (J4_2 * Q2_2 + Q4_2 * J2_2) + (J4_3 * Q2_3 + Q4_3 * J2_3) + (J4_4 * Q2_4 + Q4_4 * J2_4) + (J4_5 * Q2_5 + Q4_5 * J2_5)
        M43 = Iw10 + (J4_0 * Q3_0 + Q4_0 * J3_0) + (J4_1 * Q3_1 + Q4_1 * J3_1) + (J4_2 * Q3_2 + Q4_2 * J3_2) + (J4_3 * Q3_3 + Q4_3 * J3_3) + (J4_4 * Q3_4 + Q4_4 * J3_4) + (J4_5 * Q3_5 + Q4_5 * J3_5)
        M44 = Iw11 + (J4_0 * Q4_0 + Q4_0 * J4_0) + (J4_1 * Q4_1 + Q4_1 * J4_1) + (J4_2 * Q4_2 + Q4_2 * J4_2) + (J4_3 * Q4_3 + Q4_3 * J4_3) + (J4_4 * Q4_4 + Q4_4 * J4_4) + (J4_5 * Q4_5 + Q4_5 * J4_5)
        M50 = (J5_0 * Q0_0 + Q5_0 * J0_0) + (J5_1 * Q0_1 + Q5_1 * J0_1) + (J5_2 * Q0_2 + Q5_2 * J0_2) + (J5_3 * Q0_3 + Q5_3 * J0_3) + (J5_4 * Q0_4 + Q5_4 * J0_4) + (J5_5 * Q0_5 + Q5_5 * J0_5)
        M51 = (J5_0 * Q1_0 + Q5_0 * J1_0) + (J5_1 * Q1_1 + Q5_1 * J1_1) + (J5_2 * Q1_2 + Q5_2 * J1_2) + (J5_3 * Q1_3 + Q5_3 * J1_3) + (J5_4 * Q1_4 + Q5_4 * J1_4) + (J5_5 * Q1_5 + Q5_5 * J1_5)
        M52 = (J5_0 * Q2_0 + Q5_0 * J2_0) + (J5_1 * Q2_1 + Q5_1 * J2_1) + (J5_2 * Q2_2 + Q5_2 * J2_2) + (J5_3 * Q2_3 + Q5_3 * J2_3) + (J5_4 * Q2_4 + Q5_4 * J2_4) + (J5_5 * Q2_5 + Q5_5 * J2_5)
        M53 = Iw20 + (J5_0 * Q3_0 + Q5_0 * J3_0) + (J5_1 * Q3_1 + Q5_1 * J3_1) + (J5_2 * Q3_2 + Q5_2 * J3_2) + (J5_3 * Q3_3 + Q5_3 * J3_3) + (J5_4 * Q3_4 + Q5_4 * J3_4) + (J5_5 * Q3_5 + Q5_5 * J3_5)
        M54 = Iw21 + (J5_0 * Q4_0 + Q5_0 * J4_0) + (J5_1 * Q4_1 + Q5_1 * J4_1) + (J5_2 * Q4_2 + Q5_2 * J4_2) + (J5_3 * Q4_3 + Q5_3 * J4_3) + (J5_4 * Q4_4 + Q5_4 * J4_4) + (J5_5 * Q4_5 + Q5_5 * J4_5)
        M55 = Iw22 + (J5_0 * Q5_0 + Q5_0 * J5_0) + (J5_1 * Q5_1 + Q5_1 * J5_1) + (J5_2 * Q5_2 + Q5_2 * J5_2) + (J5_3 * Q5_3 + Q5_3 * J5_3) + (J5_4 * Q5_4 + Q5_4 * J5_4) + (J5_5 * Q5_5 + Q5_5 * J5_5)
        # Cholesky M = L Lᵀ (M is symmetric positive definite); reciprocals of the diagonal are kept
        inv0 = 1.0 / math.sqrt(M00)
        L10 = (M10) * inv0
        inv1 = 1.0 / math.sqrt(M11 - L10 * L10)
        L20 = (M20) * inv0
        L21 = (M21 - L20 * L10) * inv1
        inv2 = 1.0 / math.sqrt(M22 - L20 * L20 - L21 * L21)
        L30 = (M30) * inv0
        L31 = (M31 - L30 * L10) * inv1
        L32 = (M32 - L30 * L20 - L31 * L21) * inv2
        inv3 = 1.0 / math.sqrt(M33 - L30 * L30 - L31 * L31 - L32 * L32)
        L40 = (M40) * inv0
        L41 = (M41 - L40 * L10) * inv1
        L42 = (M42 - L40 * L20 - L41 * L21) * inv2
        L43 = (M43 - L40 * L30 - L41 * L31 - L42 * L32) * inv3
        inv4 = 1.0 / math.sqrt(M44 - L40 * L40 - L41 * L41 - L42 * L42 - L43 * L43)
        L50 = (M50) * inv0
        L51 = (M51 - L50 * L10) * inv1
        L52 = (M52 - L50 * L20 - L51 * L21) * inv2
        L53 = (M53 - L50 * L30 - L51 * L31 - L52 * L32) * inv3
        L54 = (M54 - L50 * L40 - L51 * L41 - L52 * L42 - L53 * L43) * inv4
        inv5 = 1.0 / math.sqrt(M55 - L50 * L50 - L51 * L51 - L52 * L52 - L53 * L53 - L54 * L54)
        ws[480 + j] = L10  # CHOL[0]
        ws[484 + j] = L20  # CHOL[1]
        ws[488 + j] = L21  # CHOL[2]
        ws[492 + j] = L30  # CHOL[3]
        ws[496 + j] = L31  # CHOL[4]
        ws[500 + j] = L32  # CHOL[5]
        ws[504 + j] = L40  # CHOL[6]
        ws[508 + j] = L41  # CHOL[7]
        ws[512 + j] = L42  # CHOL[8]
        ws[516 + j] = L43  # CHOL[9]
        ws[520 + j] = L50  # CHOL[10]
        ws[524 + j] = L51  # CHOL[11]
        ws[528 + j] = L52  # CHOL[12]
        ws[532 + j] = L53  # CHOL[13]
        ws[536 + j] = L54  # CHOL[14]
        ws[540 + j] = inv0  # CHOLINV[0]
        ws[544 + j] = inv1  # CHOLINV[1]
        ws[548 + j] = inv2  # CHOLINV[2]
        ws[552 + j] = inv3  # CHOLINV[3]
        ws[556 + j] = inv4  # CHOLINV[4]
        ws[560 + j] = inv5  # CHOLINV[5]
        # rhs without τ: gravity (only its z force: Σ r_i = 0) minus the platform-side bias, which is
        # ω × I_w ω + the link ends' inertia forces m_l/6 a_U0 at the spherical joints
        hx = Iw00 * omx + Iw10 * omy + Iw20 * omz
        hy = Iw10 * omx + Iw11 * omy + Iw21 * omz
        hz = Iw20 * omx + Iw21 * omy + Iw22 * omz
        ws[456 + j] = -(coupling * (aux_0 + aux_1 + aux_2 + aux_3 + aux_4 + aux_5))  # RHS0[0]
        ws[460 + j] = -(coupling * (auy_0 + auy_1 + auy_2 + auy_3 + auy_4 + auy_5))  # RHS0[1]
        ws[464 + j] = gravity_force  # RHS0[2]
        ws[468 + j] = -(omy * hz - omz * hy) + coupling * (rz_0 * auy_0 + rz_1 * auy_1 + rz_2 * auy_2 + rz_3 * auy_3 + rz_4 * auy_4 + rz_5 * auy_5)  # RHS0[3]
        ws[472 + j] = -(omz * hx - omx * hz) - coupling * (rz_0 * aux_0 + rz_1 * aux_1 + rz_2 * aux_2 + rz_3 * aux_3 + rz_4 * aux_4 + rz_5 * aux_5)  # RHS0[4]
        ws[476 + j] = -(omx * hy - omy * hx) - coupling * ((rx_0 * auy_0 - ry_0 * aux_0) + (rx_1 * auy_1 - ry_1 * aux_1) + (rx_2 * auy_2 - ry_2 * aux_2) + (rx_3 * auy_3 - ry_3 * aux_3) + (rx_4 * auy_4 - ry_4 * aux_4) + (rx_5 * auy_5 - ry_5 * aux_5))  # RHS0[5]


@njit(cache=True, error_model="numpy")
def _coulomb_4(ws):
    """Coulomb friction: T0 -= τ_c tanh(ψ'/v) for each leg at the stage state (PSID), each lane with its
    own τ_c and v (a lane without Coulomb friction subtracts 0, which changes no bit of T0).
    """
    for j in range(4):
        coulomb = ws[1004 + j]  # P[33]
        coulomb_velocity = ws[1008 + j]  # P[34]
        ws[432 + j] = ws[432 + j] - coulomb * math.tanh(ws[264 + j] / coulomb_velocity)  # T0[0], T0[0], PSID[0]
        ws[436 + j] = ws[436 + j] - coulomb * math.tanh(ws[268 + j] / coulomb_velocity)  # T0[1], T0[1], PSID[1]
        ws[440 + j] = ws[440 + j] - coulomb * math.tanh(ws[272 + j] / coulomb_velocity)  # T0[2], T0[2], PSID[2]
        ws[444 + j] = ws[444 + j] - coulomb * math.tanh(ws[276 + j] / coulomb_velocity)  # T0[3], T0[3], PSID[3]
        ws[448 + j] = ws[448 + j] - coulomb * math.tanh(ws[280 + j] / coulomb_velocity)  # T0[4], T0[4], PSID[4]
        ws[452 + j] = ws[452 + j] - coulomb * math.tanh(ws[284 + j] / coulomb_velocity)  # T0[5], T0[5], PSID[5]


@njit(cache=True, error_model="numpy")
def _finish_4(ws):
    """Pose accelerations ACC of the stage under the held torque TAU: solve M_v (O'', α) = rhs
    with the Cholesky factor, then θ'' = E⁻¹ (α - E' θ') (sim.kinematics.euler_rates_from_omega).
    """
    for j in range(4):
        s0 = ws[588 + j] + ws[432 + j]  # TAU[0], T0[0]
        s1 = ws[592 + j] + ws[436 + j]  # TAU[1], T0[1]
        s2 = ws[596 + j] + ws[440 + j]  # TAU[2], T0[2]
        s3 = ws[600 + j] + ws[444 + j]  # TAU[3], T0[3]
        s4 = ws[604 + j] + ws[448 + j]  # TAU[4], T0[4]
        s5 = ws[608 + j] + ws[452 + j]  # TAU[5], T0[5]
        r0 = ws[456 + j] + ws[288 + j] * s0 + ws[312 + j] * s1 + ws[336 + j] * s2 + ws[360 + j] * s3 + ws[384 + j] * s4 + ws[408 + j] * s5
        r1 = ws[460 + j] + ws[292 + j] * s0 + ws[316 + j] * s1 + ws[340 + j] * s2 + ws[364 + j] * s3 + ws[388 + j] * s4 + ws[412 + j] * s5
        r2 = ws[464 + j] + ws[296 + j] * s0 + ws[320 + j] * s1 + ws[344 + j] * s2 + ws[368 + j] * s3 + ws[392 + j] * s4 + ws[416 + j] * s5
        r3 = ws[468 + j] + ws[300 + j] * s0 + ws[324 + j] * s1 + ws[348 + j] * s2 + ws[372 + j] * s3 + ws[396 + j] * s4 + ws[420 + j] * s5
        r4 = ws[472 + j] + ws[304 + j] * s0 + ws[328 + j] * s1 + ws[352 + j] * s2 + ws[376 + j] * s3 + ws[400 + j] * s4 + ws[424 + j] * s5
        r5 = ws[476 + j] + ws[308 + j] * s0 + ws[332 + j] * s1 + ws[356 + j] * s2 + ws[380 + j] * s3 + ws[404 + j] * s4 + ws[428 + j] * s5
        inv0 = ws[540 + j]  # CHOLINV[0]
        L10 = ws[480 + j]  # CHOL[0]
        inv1 = ws[544 + j]  # CHOLINV[1]
        L20 = ws[484 + j]  # CHOL[1]
        L21 = ws[488 + j]  # CHOL[2]
        inv2 = ws[548 + j]  # CHOLINV[2]
        L30 = ws[492 + j]  # CHOL[3]
        L31 = ws[496 + j]  # CHOL[4]
        L32 = ws[500 + j]  # CHOL[5]
        inv3 = ws[552 + j]  # CHOLINV[3]
        L40 = ws[504 + j]  # CHOL[6]
        L41 = ws[508 + j]  # CHOL[7]
        L42 = ws[512 + j]  # CHOL[8]
        L43 = ws[516 + j]  # CHOL[9]
        inv4 = ws[556 + j]  # CHOLINV[4]
        L50 = ws[520 + j]  # CHOL[10]
        L51 = ws[524 + j]  # CHOL[11]
        L52 = ws[528 + j]  # CHOL[12]
        L53 = ws[532 + j]  # CHOL[13]
        L54 = ws[536 + j]  # CHOL[14]
        inv5 = ws[560 + j]  # CHOLINV[5]
        # forward substitution L y = r, then back substitution Lᵀ a = y
        y0 = (r0) * inv0
        y1 = (r1 - L10 * y0) * inv1
        y2 = (r2 - L20 * y0 - L21 * y1) * inv2
        y3 = (r3 - L30 * y0 - L31 * y1 - L32 * y2) * inv3
        y4 = (r4 - L40 * y0 - L41 * y1 - L42 * y2 - L43 * y3) * inv4
        y5 = (r5 - L50 * y0 - L51 * y1 - L52 * y2 - L53 * y3 - L54 * y4) * inv5
        a5 = (y5) * inv5
        a4 = (y4 - L54 * a5) * inv4
        a3 = (y3 - L43 * a4 - L53 * a5) * inv3
        a2 = (y2 - L32 * a3 - L42 * a4 - L52 * a5) * inv2
        a1 = (y1 - L21 * a2 - L31 * a3 - L41 * a4 - L51 * a5) * inv1
        a0 = (y0 - L10 * a1 - L20 * a2 - L30 * a3 - L40 * a4 - L50 * a5) * inv0
        cp = ws[152 + j]  # TRIG[2]
        sp = ws[156 + j]  # TRIG[3]
        cy = ws[160 + j]  # TRIG[4]
        sy = ws[164 + j]  # TRIG[5]
        roll_d = ws[84 + j]  # VS[3]
        pitch_d = ws[88 + j]  # VS[4]
        yaw_d = ws[92 + j]  # VS[5]
        # E' θ' in the operation order of sim.kinematics.euler_rate_dot_times_rates
        b0 = a3 - ((-sy * cp * yaw_d - cy * sp * pitch_d) * roll_d - cy * yaw_d * pitch_d)
        b1 = a4 - ((cy * cp * yaw_d - sy * sp * pitch_d) * roll_d - sy * yaw_d * pitch_d)
        b2 = a5 - (-cp * pitch_d * roll_d)
        roll_dd = (cy * b0 + sy * b1) / cp
        ws[564 + j] = a0  # ACC[0]
        ws[568 + j] = a1  # ACC[1]
        ws[572 + j] = a2  # ACC[2]
        ws[576 + j] = roll_dd  # ACC[3]
        ws[580 + j] = -sy * b0 + cy * b1  # ACC[4]
        ws[584 + j] = b2 + sp * roll_dd  # ACC[5]


@njit(cache=True, error_model="numpy")
def _rk_4(ws, stage, dt):
    """RK4 bookkeeping after stage 1…4, in the operation order of sim.engines.numpy.rk4_step: the sums
    SX, SV of k1 + 2 k2 + 2 k3 + k4, the next stage's state XS, VS, and after stage 4 the new X, V.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    if stage == 1:
        for j in range(4):
            ws[96 + j] = ws[72 + j]  # SX[0], VS[0]
            ws[120 + j] = ws[564 + j]  # SV[0], ACC[0]
            ws[48 + j] = ws[0 + j] + half * ws[72 + j]  # XS[0], X[0], VS[0]
            ws[72 + j] = ws[24 + j] + half * ws[564 + j]  # VS[0], V[0], ACC[0]
            ws[100 + j] = ws[76 + j]  # SX[1], VS[1]
            ws[124 + j] = ws[568 + j]  # SV[1], ACC[1]
            ws[52 + j] = ws[4 + j] + half * ws[76 + j]  # XS[1], X[1], VS[1]
            ws[76 + j] = ws[28 + j] + half * ws[568 + j]  # VS[1], V[1], ACC[1]
            ws[104 + j] = ws[80 + j]  # SX[2], VS[2]
            ws[128 + j] = ws[572 + j]  # SV[2], ACC[2]
            ws[56 + j] = ws[8 + j] + half * ws[80 + j]  # XS[2], X[2], VS[2]
            ws[80 + j] = ws[32 + j] + half * ws[572 + j]  # VS[2], V[2], ACC[2]
            ws[108 + j] = ws[84 + j]  # SX[3], VS[3]
            ws[132 + j] = ws[576 + j]  # SV[3], ACC[3]
            ws[60 + j] = ws[12 + j] + half * ws[84 + j]  # XS[3], X[3], VS[3]
            ws[84 + j] = ws[36 + j] + half * ws[576 + j]  # VS[3], V[3], ACC[3]
            ws[112 + j] = ws[88 + j]  # SX[4], VS[4]
            ws[136 + j] = ws[580 + j]  # SV[4], ACC[4]
            ws[64 + j] = ws[16 + j] + half * ws[88 + j]  # XS[4], X[4], VS[4]
            ws[88 + j] = ws[40 + j] + half * ws[580 + j]  # VS[4], V[4], ACC[4]
            ws[116 + j] = ws[92 + j]  # SX[5], VS[5]
            ws[140 + j] = ws[584 + j]  # SV[5], ACC[5]
            ws[68 + j] = ws[20 + j] + half * ws[92 + j]  # XS[5], X[5], VS[5]
            ws[92 + j] = ws[44 + j] + half * ws[584 + j]  # VS[5], V[5], ACC[5]
    elif stage == 2 or stage == 3:
        step = half if stage == 2 else dt
        for j in range(4):
            ws[96 + j] = ws[96 + j] + 2.0 * ws[72 + j]  # SX[0], SX[0], VS[0]
            ws[120 + j] = ws[120 + j] + 2.0 * ws[564 + j]  # SV[0], SV[0], ACC[0]
            ws[48 + j] = ws[0 + j] + step * ws[72 + j]  # XS[0], X[0], VS[0]
            ws[72 + j] = ws[24 + j] + step * ws[564 + j]  # VS[0], V[0], ACC[0]
            ws[100 + j] = ws[100 + j] + 2.0 * ws[76 + j]  # SX[1], SX[1], VS[1]
            ws[124 + j] = ws[124 + j] + 2.0 * ws[568 + j]  # SV[1], SV[1], ACC[1]
            ws[52 + j] = ws[4 + j] + step * ws[76 + j]  # XS[1], X[1], VS[1]
            ws[76 + j] = ws[28 + j] + step * ws[568 + j]  # VS[1], V[1], ACC[1]
            ws[104 + j] = ws[104 + j] + 2.0 * ws[80 + j]  # SX[2], SX[2], VS[2]
            ws[128 + j] = ws[128 + j] + 2.0 * ws[572 + j]  # SV[2], SV[2], ACC[2]
            ws[56 + j] = ws[8 + j] + step * ws[80 + j]  # XS[2], X[2], VS[2]
            ws[80 + j] = ws[32 + j] + step * ws[572 + j]  # VS[2], V[2], ACC[2]
            ws[108 + j] = ws[108 + j] + 2.0 * ws[84 + j]  # SX[3], SX[3], VS[3]
            ws[132 + j] = ws[132 + j] + 2.0 * ws[576 + j]  # SV[3], SV[3], ACC[3]
            ws[60 + j] = ws[12 + j] + step * ws[84 + j]  # XS[3], X[3], VS[3]
            ws[84 + j] = ws[36 + j] + step * ws[576 + j]  # VS[3], V[3], ACC[3]
            ws[112 + j] = ws[112 + j] + 2.0 * ws[88 + j]  # SX[4], SX[4], VS[4]
            ws[136 + j] = ws[136 + j] + 2.0 * ws[580 + j]  # SV[4], SV[4], ACC[4]
            ws[64 + j] = ws[16 + j] + step * ws[88 + j]  # XS[4], X[4], VS[4]
            ws[88 + j] = ws[40 + j] + step * ws[580 + j]  # VS[4], V[4], ACC[4]
            ws[116 + j] = ws[116 + j] + 2.0 * ws[92 + j]  # SX[5], SX[5], VS[5]
            ws[140 + j] = ws[140 + j] + 2.0 * ws[584 + j]  # SV[5], SV[5], ACC[5]
            ws[68 + j] = ws[20 + j] + step * ws[92 + j]  # XS[5], X[5], VS[5]
            ws[92 + j] = ws[44 + j] + step * ws[584 + j]  # VS[5], V[5], ACC[5]
    else:
        for j in range(4):
            x_new = ws[0 + j] + sixth * (ws[96 + j] + ws[72 + j])  # X[0], SX[0], VS[0]
            v_new = ws[24 + j] + sixth * (ws[120 + j] + ws[564 + j])  # V[0], SV[0], ACC[0]
            ws[0 + j] = x_new  # X[0]
            ws[24 + j] = v_new  # V[0]
            ws[48 + j] = x_new  # XS[0]
            ws[72 + j] = v_new  # VS[0]
            x_new = ws[4 + j] + sixth * (ws[100 + j] + ws[76 + j])  # X[1], SX[1], VS[1]
            v_new = ws[28 + j] + sixth * (ws[124 + j] + ws[568 + j])  # V[1], SV[1], ACC[1]
            ws[4 + j] = x_new  # X[1]
            ws[28 + j] = v_new  # V[1]
            ws[52 + j] = x_new  # XS[1]
            ws[76 + j] = v_new  # VS[1]
            x_new = ws[8 + j] + sixth * (ws[104 + j] + ws[80 + j])  # X[2], SX[2], VS[2]
            v_new = ws[32 + j] + sixth * (ws[128 + j] + ws[572 + j])  # V[2], SV[2], ACC[2]
            ws[8 + j] = x_new  # X[2]
            ws[32 + j] = v_new  # V[2]
            ws[56 + j] = x_new  # XS[2]
            ws[80 + j] = v_new  # VS[2]
            x_new = ws[12 + j] + sixth * (ws[108 + j] + ws[84 + j])  # X[3], SX[3], VS[3]
            v_new = ws[36 + j] + sixth * (ws[132 + j] + ws[576 + j])  # V[3], SV[3], ACC[3]
            ws[12 + j] = x_new  # X[3]
            ws[36 + j] = v_new  # V[3]
            ws[60 + j] = x_new  # XS[3]
            ws[84 + j] = v_new  # VS[3]
            x_new = ws[16 + j] + sixth * (ws[112 + j] + ws[88 + j])  # X[4], SX[4], VS[4]
            v_new = ws[40 + j] + sixth * (ws[136 + j] + ws[580 + j])  # V[4], SV[4], ACC[4]
            ws[16 + j] = x_new  # X[4]
            ws[40 + j] = v_new  # V[4]
            ws[64 + j] = x_new  # XS[4]
            ws[88 + j] = v_new  # VS[4]
            x_new = ws[20 + j] + sixth * (ws[116 + j] + ws[92 + j])  # X[5], SX[5], VS[5]
            v_new = ws[44 + j] + sixth * (ws[140 + j] + ws[584 + j])  # V[5], SV[5], ACC[5]
            ws[20 + j] = x_new  # X[5]
            ws[44 + j] = v_new  # V[5]
            ws[68 + j] = x_new  # XS[5]
            ws[92 + j] = v_new  # VS[5]


@njit(cache=True, error_model="numpy")
def _sample_4(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X, rec_psi, rec_tau, rec_measured):
    """Sample k of the closed loop for each lane (sim.engines.numpy.run, steps 1-3).

    From the stage-1 kinematics at X (CPS, SPS, MARGIN, RHO2): the true ψ(k) unwrapped against
    ψ(k-1), the divergence test, the cost sums, the measurement (noise, encoder, delay: sim.sensor),
    the controller, the actuator lag and the clipped torque TAU. A lane
    that diverges records k in KDIV; from then on its state is pinned to the reference with zero
    torque so that it computes only finite, harmless numbers. Lanes start..start+3 are
    lanes start… of the batch, of scenarios `scenarios`; those ≥ n are padding and record nothing.
    history: the block's delay line, measurement of slot q, joint i, lane j at (q * 6 + i) * 4 + j.
    Returns (lanes alive, lanes that diverged at this sample).
    """
    alive = 0
    died = 0
    for j in range(4):
        s = scenarios[j]
        if ws[860 + j] == 0.0:  # ALIVE
            _pin_4(ws, j, s, k, tracks)
            continue
        prev0 = ws[636 + j]  # PSI[0]
        d0 = math.atan2(ws[192 + j], ws[168 + j]) - prev0 + PI  # SPS[0], CPS[0]
        psi0 = prev0 + ((d0 - TWO_PI * math.floor(d0 / TWO_PI)) - PI)
        je0 = tracks[s, k, PSI_REF, 0] - psi0
        prev1 = ws[640 + j]  # PSI[1]
        d1 = math.atan2(ws[196 + j], ws[172 + j]) - prev1 + PI  # SPS[1], CPS[1]
        psi1 = prev1 + ((d1 - TWO_PI * math.floor(d1 / TWO_PI)) - PI)
        je1 = tracks[s, k, PSI_REF, 1] - psi1
        prev2 = ws[644 + j]  # PSI[2]
        d2 = math.atan2(ws[200 + j], ws[176 + j]) - prev2 + PI  # SPS[2], CPS[2]
        psi2 = prev2 + ((d2 - TWO_PI * math.floor(d2 / TWO_PI)) - PI)
        je2 = tracks[s, k, PSI_REF, 2] - psi2
        prev3 = ws[648 + j]  # PSI[3]
        d3 = math.atan2(ws[204 + j], ws[180 + j]) - prev3 + PI  # SPS[3], CPS[3]
        psi3 = prev3 + ((d3 - TWO_PI * math.floor(d3 / TWO_PI)) - PI)
        je3 = tracks[s, k, PSI_REF, 3] - psi3
        prev4 = ws[652 + j]  # PSI[4]
        d4 = math.atan2(ws[208 + j], ws[184 + j]) - prev4 + PI  # SPS[4], CPS[4]
        psi4 = prev4 + ((d4 - TWO_PI * math.floor(d4 / TWO_PI)) - PI)
        je4 = tracks[s, k, PSI_REF, 4] - psi4
        prev5 = ws[656 + j]  # PSI[5]
        d5 = math.atan2(ws[212 + j], ws[188 + j]) - prev5 + PI  # SPS[5], CPS[5]
        psi5 = prev5 + ((d5 - TWO_PI * math.floor(d5 / TWO_PI)) - PI)
        je5 = tracks[s, k, PSI_REF, 5] - psi5
        ok = (
            math.isfinite(ws[0 + j]) and  # X[0]
            math.isfinite(ws[4 + j]) and  # X[1]
            math.isfinite(ws[8 + j]) and  # X[2]
            math.isfinite(ws[12 + j]) and  # X[3]
            math.isfinite(ws[16 + j]) and  # X[4]
            math.isfinite(ws[20 + j]) and  # X[5]
            math.isfinite(ws[24 + j]) and  # V[0]
            math.isfinite(ws[28 + j]) and  # V[1]
            math.isfinite(ws[32 + j]) and  # V[2]
            math.isfinite(ws[36 + j]) and  # V[3]
            math.isfinite(ws[40 + j]) and  # V[4]
            math.isfinite(ws[44 + j]) and  # V[5]
            ws[216 + j] >= 0.0 and  # MARGIN[0]
            ws[220 + j] >= 0.0 and  # MARGIN[1]
            ws[224 + j] >= 0.0 and  # MARGIN[2]
            ws[228 + j] >= 0.0 and  # MARGIN[3]
            ws[232 + j] >= 0.0 and  # MARGIN[4]
            ws[236 + j] >= 0.0 and  # MARGIN[5]
            ws[240 + j] > 0.0 and  # RHO2[0]
            ws[244 + j] > 0.0 and  # RHO2[1]
            ws[248 + j] > 0.0 and  # RHO2[2]
            ws[252 + j] > 0.0 and  # RHO2[3]
            ws[256 + j] > 0.0 and  # RHO2[4]
            ws[260 + j] > 0.0 and  # RHO2[5]
            abs(je0) <= PI and
            abs(je1) <= PI and
            abs(je2) <= PI and
            abs(je3) <= PI and
            abs(je4) <= PI and
            abs(je5) <= PI
        )
        if not ok:
            ws[860 + j] = 0.0  # ALIVE
            ws[864 + j] = k  # KDIV
            died += 1
            _pin_4(ws, j, s, k, tracks)
            continue
        alive += 1
        # Eq. 12 and the e_MS sum: squared_sum(joint) + squared_sum(pose), each left to right
        pe0 = tracks[s, k, X_REF, 0] - ws[0 + j]  # X[0]
        pe1 = tracks[s, k, X_REF, 1] - ws[4 + j]  # X[1]
        pe2 = tracks[s, k, X_REF, 2] - ws[8 + j]  # X[2]
        pe3 = tracks[s, k, X_REF, 3] - ws[12 + j]  # X[3]
        pe4 = tracks[s, k, X_REF, 4] - ws[16 + j]  # X[4]
        pe5 = tracks[s, k, X_REF, 5] - ws[20 + j]  # X[5]
        ws[804 + j] = ws[804 + j] + ((je0 * je0 + je1 * je1 + je2 * je2 + je3 * je3 + je4 * je4 + je5 * je5) + (pe0 * pe0 + pe1 * pe1 + pe2 * pe2 + pe3 * pe3 + pe4 * pe4 + pe5 * pe5))  # COST, COST
        jd0 = je0 * RAD_TO_DEG
        jd1 = je1 * RAD_TO_DEG
        jd2 = je2 * RAD_TO_DEG
        jd3 = je3 * RAD_TO_DEG
        jd4 = je4 * RAD_TO_DEG
        jd5 = je5 * RAD_TO_DEG
        ws[808 + j] = ws[808 + j] + (jd0 * jd0 + jd1 * jd1 + jd2 * jd2 + jd3 * jd3 + jd4 * jd4 + jd5 * jd5)  # JSQ, JSQ
        # the encoder: noise, then the nearest level (sim.sensor.quantise), then the delay line
        m0 = psi0 + tracks[s, k, NOISE, 0]
        m1 = psi1 + tracks[s, k, NOISE, 1]
        m2 = psi2 + tracks[s, k, NOISE, 2]
        m3 = psi3 + tracks[s, k, NOISE, 3]
        m4 = psi4 + tracks[s, k, NOISE, 4]
        m5 = psi5 + tracks[s, k, NOISE, 5]
        resolution = ws[1020 + j]  # P[37]
        if resolution != 0.0:
            m0 = math.floor(m0 / resolution + 0.5) * resolution
            m1 = math.floor(m1 / resolution + 0.5) * resolution
            m2 = math.floor(m2 / resolution + 0.5) * resolution
            m3 = math.floor(m3 / resolution + 0.5) * resolution
            m4 = math.floor(m4 / resolution + 0.5) * resolution
            m5 = math.floor(m5 / resolution + 0.5) * resolution
        delay = int(ws[1024 + j])  # P[38]
        if delay != 0:
            slot = (k % (delay + 1)) * 6 * 4 + j
            back = (max(k - delay, 0) % (delay + 1)) * 6 * 4 + j
            history[slot + 0] = m0
            history[slot + 4] = m1
            history[slot + 8] = m2
            history[slot + 12] = m3
            history[slot + 16] = m4
            history[slot + 20] = m5
            m0 = history[back + 0]
            m1 = history[back + 4]
            m2 = history[back + 8]
            m3 = history[back + 12]
            m4 = history[back + 16]
            m5 = history[back + 20]
        e0 = tracks[s, k, PSI_REF, 0] - m0
        e1 = tracks[s, k, PSI_REF, 1] - m1
        e2 = tracks[s, k, PSI_REF, 2] - m2
        e3 = tracks[s, k, PSI_REF, 3] - m3
        e4 = tracks[s, k, PSI_REF, 4] - m4
        e5 = tracks[s, k, PSI_REF, 5] - m5
        if controller == PID:
            state_e_prev0 = ws[660 + j]  # C0[0]
            state_e_prev1 = ws[664 + j]  # C0[1]
            state_e_prev2 = ws[668 + j]  # C0[2]
            state_e_prev3 = ws[672 + j]  # C0[3]
            state_e_prev4 = ws[676 + j]  # C0[4]
            state_e_prev5 = ws[680 + j]  # C0[5]
            state_integral0 = ws[684 + j]  # C1[0]
            state_integral1 = ws[688 + j]  # C1[1]
            state_integral2 = ws[692 + j]  # C1[2]
            state_integral3 = ws[696 + j]  # C1[3]
            state_integral4 = ws[700 + j]  # C1[4]
            state_integral5 = ws[704 + j]  # C1[5]
            integral0 = state_integral0 + e0
            integral1 = state_integral1 + e1
            integral2 = state_integral2 + e2
            integral3 = state_integral3 + e3
            integral4 = state_integral4 + e4
            integral5 = state_integral5 + e5
            command0 = ws[708 + j] * e0 + ws[732 + j] * (dt * integral0) + ws[756 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt)  # G0[0], G1[0], G2[0]
            command1 = ws[712 + j] * e1 + ws[736 + j] * (dt * integral1) + ws[760 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt)  # G0[1], G1[1], G2[1]
            command2 = ws[716 + j] * e2 + ws[740 + j] * (dt * integral2) + ws[764 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt)  # G0[2], G1[2], G2[2]
            command3 = ws[720 + j] * e3 + ws[744 + j] * (dt * integral3) + ws[768 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt)  # G0[3], G1[3], G2[3]
            command4 = ws[724 + j] * e4 + ws[748 + j] * (dt * integral4) + ws[772 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt)  # G0[4], G1[4], G2[4]
            command5 = ws[728 + j] * e5 + ws[752 + j] * (dt * integral5) + ws[776 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt)  # G0[5], G1[5], G2[5]
            ws[660 + j] = e0  # C0[0]
            ws[664 + j] = e1  # C0[1]
            ws[668 + j] = e2  # C0[2]
            ws[672 + j] = e3  # C0[3]
            ws[676 + j] = e4  # C0[4]
            ws[680 + j] = e5  # C0[5]
            ws[684 + j] = integral0  # C1[0]
            ws[688 + j] = integral1  # C1[1]
            ws[692 + j] = integral2  # C1[2]
            ws[696 + j] = integral3  # C1[3]
            ws[700 + j] = integral4  # C1[4]
            ws[704 + j] = integral5  # C1[5]
        elif controller == FIC_POSITIONAL:
            state_e_prev0 = ws[660 + j]  # C0[0]
            state_e_prev1 = ws[664 + j]  # C0[1]
            state_e_prev2 = ws[668 + j]  # C0[2]
            state_e_prev3 = ws[672 + j]  # C0[3]
            state_e_prev4 = ws[676 + j]  # C0[4]
            state_e_prev5 = ws[680 + j]  # C0[5]
            command0 = ws[756 + j] * _fuzzy(_clip(ws[708 + j] * e0, 1.0), _clip(ws[732 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt), 1.0), table)  # G2[0], G0[0], G1[0]
            command1 = ws[760 + j] * _fuzzy(_clip(ws[712 + j] * e1, 1.0), _clip(ws[736 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt), 1.0), table)  # G2[1], G0[1], G1[1]
            command2 = ws[764 + j] * _fuzzy(_clip(ws[716 + j] * e2, 1.0), _clip(ws[740 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt), 1.0), table)  # G2[2], G0[2], G1[2]
            command3 = ws[768 + j] * _fuzzy(_clip(ws[720 + j] * e3, 1.0), _clip(ws[744 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt), 1.0), table)  # G2[3], G0[3], G1[3]
            command4 = ws[772 + j] * _fuzzy(_clip(ws[724 + j] * e4, 1.0), _clip(ws[748 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt), 1.0), table)  # G2[4], G0[4], G1[4]
            command5 = ws[776 + j] * _fuzzy(_clip(ws[728 + j] * e5, 1.0), _clip(ws[752 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt), 1.0), table)  # G2[5], G0[5], G1[5]
            ws[660 + j] = e0  # C0[0]
            ws[664 + j] = e1  # C0[1]
            ws[668 + j] = e2  # C0[2]
            ws[672 + j] = e3  # C0[3]
            ws[676 + j] = e4  # C0[4]
            ws[680 + j] = e5  # C0[5]
        elif controller == FIC_INCREMENTAL:
            state_e_prev0 = ws[660 + j]  # C0[0]
            state_e_prev1 = ws[664 + j]  # C0[1]
            state_e_prev2 = ws[668 + j]  # C0[2]
            state_e_prev3 = ws[672 + j]  # C0[3]
            state_e_prev4 = ws[676 + j]  # C0[4]
            state_e_prev5 = ws[680 + j]  # C0[5]
            command0 = ws[588 + j] + ws[756 + j] * _fuzzy(_clip(ws[708 + j] * e0, 1.0), _clip(ws[732 + j] * ((e0 - (e0 if k == 0 else state_e_prev0)) / dt), 1.0), table)
            command1 = ws[592 + j] + ws[760 + j] * _fuzzy(_clip(ws[712 + j] * e1, 1.0), _clip(ws[736 + j] * ((e1 - (e1 if k == 0 else state_e_prev1)) / dt), 1.0), table)
            command2 = ws[596 + j] + ws[764 + j] * _fuzzy(_clip(ws[716 + j] * e2, 1.0), _clip(ws[740 + j] * ((e2 - (e2 if k == 0 else state_e_prev2)) / dt), 1.0), table)
            command3 = ws[600 + j] + ws[768 + j] * _fuzzy(_clip(ws[720 + j] * e3, 1.0), _clip(ws[744 + j] * ((e3 - (e3 if k == 0 else state_e_prev3)) / dt), 1.0), table)
            command4 = ws[604 + j] + ws[772 + j] * _fuzzy(_clip(ws[724 + j] * e4, 1.0), _clip(ws[748 + j] * ((e4 - (e4 if k == 0 else state_e_prev4)) / dt), 1.0), table)
            command5 = ws[608 + j] + ws[776 + j] * _fuzzy(_clip(ws[728 + j] * e5, 1.0), _clip(ws[752 + j] * ((e5 - (e5 if k == 0 else state_e_prev5)) / dt), 1.0), table)
            ws[660 + j] = e0  # C0[0]
            ws[664 + j] = e1  # C0[1]
            ws[668 + j] = e2  # C0[2]
            ws[672 + j] = e3  # C0[3]
            ws[676 + j] = e4  # C0[4]
            ws[680 + j] = e5  # C0[5]
        elif controller == OBSERVER_PD:
            state_e_hat0 = ws[660 + j]  # C0[0]
            state_e_hat1 = ws[664 + j]  # C0[1]
            state_e_hat2 = ws[668 + j]  # C0[2]
            state_e_hat3 = ws[672 + j]  # C0[3]
            state_e_hat4 = ws[676 + j]  # C0[4]
            state_e_hat5 = ws[680 + j]  # C0[5]
            state_e_hat_rate0 = ws[684 + j]  # C1[0]
            state_e_hat_rate1 = ws[688 + j]  # C1[1]
            state_e_hat_rate2 = ws[692 + j]  # C1[2]
            state_e_hat_rate3 = ws[696 + j]  # C1[3]
            state_e_hat_rate4 = ws[700 + j]  # C1[4]
            state_e_hat_rate5 = ws[704 + j]  # C1[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = ws[708 + j] * state_e_hat0 + ws[732 + j] * state_e_hat_rate0  # G0[0], G1[0]
            command1 = ws[712 + j] * state_e_hat1 + ws[736 + j] * state_e_hat_rate1  # G0[1], G1[1]
            command2 = ws[716 + j] * state_e_hat2 + ws[740 + j] * state_e_hat_rate2  # G0[2], G1[2]
            command3 = ws[720 + j] * state_e_hat3 + ws[744 + j] * state_e_hat_rate3  # G0[3], G1[3]
            command4 = ws[724 + j] * state_e_hat4 + ws[748 + j] * state_e_hat_rate4  # G0[4], G1[4]
            command5 = ws[728 + j] * state_e_hat5 + ws[752 + j] * state_e_hat_rate5  # G0[5], G1[5]
            ws[660 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[780 + j] * innovation0)  # C0[0], G3[0]
            ws[664 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[784 + j] * innovation1)  # C0[1], G3[1]
            ws[668 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[788 + j] * innovation2)  # C0[2], G3[2]
            ws[672 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[792 + j] * innovation3)  # C0[3], G3[3]
            ws[676 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[796 + j] * innovation4)  # C0[4], G3[4]
            ws[680 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[800 + j] * innovation5)  # C0[5], G3[5]
            ws[684 + j] = state_e_hat_rate0 + dt * (ws[756 + j] * innovation0)  # C1[0], G2[0]
            ws[688 + j] = state_e_hat_rate1 + dt * (ws[760 + j] * innovation1)  # C1[1], G2[1]
            ws[692 + j] = state_e_hat_rate2 + dt * (ws[764 + j] * innovation2)  # C1[2], G2[2]
            ws[696 + j] = state_e_hat_rate3 + dt * (ws[768 + j] * innovation3)  # C1[3], G2[3]
            ws[700 + j] = state_e_hat_rate4 + dt * (ws[772 + j] * innovation4)  # C1[4], G2[4]
            ws[704 + j] = state_e_hat_rate5 + dt * (ws[776 + j] * innovation5)  # C1[5], G2[5]
        elif controller == MODEL_BASED:
            state_e_hat0 = ws[660 + j]  # C0[0]
            state_e_hat1 = ws[664 + j]  # C0[1]
            state_e_hat2 = ws[668 + j]  # C0[2]
            state_e_hat3 = ws[672 + j]  # C0[3]
            state_e_hat4 = ws[676 + j]  # C0[4]
            state_e_hat5 = ws[680 + j]  # C0[5]
            state_e_hat_rate0 = ws[684 + j]  # C1[0]
            state_e_hat_rate1 = ws[688 + j]  # C1[1]
            state_e_hat_rate2 = ws[692 + j]  # C1[2]
            state_e_hat_rate3 = ws[696 + j]  # C1[3]
            state_e_hat_rate4 = ws[700 + j]  # C1[4]
            state_e_hat_rate5 = ws[704 + j]  # C1[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = ws[708 + j] * state_e_hat0 + ws[732 + j] * state_e_hat_rate0 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 0]  # G0[0], G1[0]
            command1 = ws[712 + j] * state_e_hat1 + ws[736 + j] * state_e_hat_rate1 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 1]  # G0[1], G1[1]
            command2 = ws[716 + j] * state_e_hat2 + ws[740 + j] * state_e_hat_rate2 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 2]  # G0[2], G1[2]
            command3 = ws[720 + j] * state_e_hat3 + ws[744 + j] * state_e_hat_rate3 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 3]  # G0[3], G1[3]
            command4 = ws[724 + j] * state_e_hat4 + ws[748 + j] * state_e_hat_rate4 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 4]  # G0[4], G1[4]
            command5 = ws[728 + j] * state_e_hat5 + ws[752 + j] * state_e_hat_rate5 + tracks[s, k, MODEL_BASED_FEEDFORWARD, 5]  # G0[5], G1[5]
            ws[660 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[780 + j] * innovation0)  # C0[0], G3[0]
            ws[664 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[784 + j] * innovation1)  # C0[1], G3[1]
            ws[668 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[788 + j] * innovation2)  # C0[2], G3[2]
            ws[672 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[792 + j] * innovation3)  # C0[3], G3[3]
            ws[676 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[796 + j] * innovation4)  # C0[4], G3[4]
            ws[680 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[800 + j] * innovation5)  # C0[5], G3[5]
            ws[684 + j] = state_e_hat_rate0 + dt * (ws[756 + j] * innovation0)  # C1[0], G2[0]
            ws[688 + j] = state_e_hat_rate1 + dt * (ws[760 + j] * innovation1)  # C1[1], G2[1]
            ws[692 + j] = state_e_hat_rate2 + dt * (ws[764 + j] * innovation2)  # C1[2], G2[2]
            ws[696 + j] = state_e_hat_rate3 + dt * (ws[768 + j] * innovation3)  # C1[3], G2[3]
            ws[700 + j] = state_e_hat_rate4 + dt * (ws[772 + j] * innovation4)  # C1[4], G2[4]
            ws[704 + j] = state_e_hat_rate5 + dt * (ws[776 + j] * innovation5)  # C1[5], G2[5]
        elif controller == COMPUTED_TORQUE:
            state_e_hat0 = ws[660 + j]  # C0[0]
            state_e_hat1 = ws[664 + j]  # C0[1]
            state_e_hat2 = ws[668 + j]  # C0[2]
            state_e_hat3 = ws[672 + j]  # C0[3]
            state_e_hat4 = ws[676 + j]  # C0[4]
            state_e_hat5 = ws[680 + j]  # C0[5]
            state_e_hat_rate0 = ws[684 + j]  # C1[0]
            state_e_hat_rate1 = ws[688 + j]  # C1[1]
            state_e_hat_rate2 = ws[692 + j]  # C1[2]
            state_e_hat_rate3 = ws[696 + j]  # C1[3]
            state_e_hat_rate4 = ws[700 + j]  # C1[4]
            state_e_hat_rate5 = ws[704 + j]  # C1[5]
            acceleration0 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 0] + ws[732 + j] * state_e_hat_rate0 + ws[708 + j] * state_e_hat0  # G1[0], G0[0]
            acceleration1 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 1] + ws[736 + j] * state_e_hat_rate1 + ws[712 + j] * state_e_hat1  # G1[1], G0[1]
            acceleration2 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 2] + ws[740 + j] * state_e_hat_rate2 + ws[716 + j] * state_e_hat2  # G1[2], G0[2]
            acceleration3 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 3] + ws[744 + j] * state_e_hat_rate3 + ws[720 + j] * state_e_hat3  # G1[3], G0[3]
            acceleration4 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 4] + ws[748 + j] * state_e_hat_rate4 + ws[724 + j] * state_e_hat4  # G1[4], G0[4]
            acceleration5 = tracks[s, k, COMPUTED_TORQUE_PSI_DD_REF, 5] + ws[752 + j] * state_e_hat_rate5 + ws[728 + j] * state_e_hat5  # G1[5], G0[5]
            innovation0 = e0 - state_e_hat0
            innovation1 = e1 - state_e_hat1
            innovation2 = e2 - state_e_hat2
            innovation3 = e3 - state_e_hat3
            innovation4 = e4 - state_e_hat4
            innovation5 = e5 - state_e_hat5
            command0 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 0, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 0]
            command1 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 1, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 1]
            command2 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 2, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 2]
            command3 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 3, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 3]
            command4 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 4, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 4]
            command5 = tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 0] * acceleration0 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 1] * acceleration1 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 2] * acceleration2 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 3] * acceleration3 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 4] * acceleration4 + tracks[s, k, COMPUTED_TORQUE_INERTIA + 5, 5] * acceleration5 + tracks[s, k, COMPUTED_TORQUE_BIAS, 5]
            ws[660 + j] = state_e_hat0 + dt * (state_e_hat_rate0 + ws[780 + j] * innovation0)  # C0[0], G3[0]
            ws[664 + j] = state_e_hat1 + dt * (state_e_hat_rate1 + ws[784 + j] * innovation1)  # C0[1], G3[1]
            ws[668 + j] = state_e_hat2 + dt * (state_e_hat_rate2 + ws[788 + j] * innovation2)  # C0[2], G3[2]
            ws[672 + j] = state_e_hat3 + dt * (state_e_hat_rate3 + ws[792 + j] * innovation3)  # C0[3], G3[3]
            ws[676 + j] = state_e_hat4 + dt * (state_e_hat_rate4 + ws[796 + j] * innovation4)  # C0[4], G3[4]
            ws[680 + j] = state_e_hat5 + dt * (state_e_hat_rate5 + ws[800 + j] * innovation5)  # C0[5], G3[5]
            ws[684 + j] = state_e_hat_rate0 + dt * (ws[756 + j] * innovation0)  # C1[0], G2[0]
            ws[688 + j] = state_e_hat_rate1 + dt * (ws[760 + j] * innovation1)  # C1[1], G2[1]
            ws[692 + j] = state_e_hat_rate2 + dt * (ws[764 + j] * innovation2)  # C1[2], G2[2]
            ws[696 + j] = state_e_hat_rate3 + dt * (ws[768 + j] * innovation3)  # C1[3], G2[3]
            ws[700 + j] = state_e_hat_rate4 + dt * (ws[772 + j] * innovation4)  # C1[4], G2[4]
            ws[704 + j] = state_e_hat_rate5 + dt * (ws[776 + j] * innovation5)  # C1[5], G2[5]
        tau_max = ws[1012 + j]  # P[35]
        lag = ws[1016 + j]  # P[36]
        if lag != 0.0:
            if k != 0:
                command0 = lag * ws[612 + j] + (1.0 - lag) * command0  # LAG[0]
            ws[612 + j] = command0  # LAG[0]
            if k != 0:
                command1 = lag * ws[616 + j] + (1.0 - lag) * command1  # LAG[1]
            ws[616 + j] = command1  # LAG[1]
            if k != 0:
                command2 = lag * ws[620 + j] + (1.0 - lag) * command2  # LAG[2]
            ws[620 + j] = command2  # LAG[2]
            if k != 0:
                command3 = lag * ws[624 + j] + (1.0 - lag) * command3  # LAG[3]
            ws[624 + j] = command3  # LAG[3]
            if k != 0:
                command4 = lag * ws[628 + j] + (1.0 - lag) * command4  # LAG[4]
            ws[628 + j] = command4  # LAG[4]
            if k != 0:
                command5 = lag * ws[632 + j] + (1.0 - lag) * command5  # LAG[5]
            ws[632 + j] = command5  # LAG[5]
        tau0 = _clip(command0, tau_max)
        ws[588 + j] = tau0  # TAU[0]
        ws[812 + j] = _nan_max(ws[812 + j], abs(tau0))  # PEAK[0], PEAK[0]
        ws[836 + j] = ws[836 + j] + tau0 * tau0  # TSQ[0], TSQ[0]
        ws[636 + j] = psi0  # PSI[0]
        tau1 = _clip(command1, tau_max)
        ws[592 + j] = tau1  # TAU[1]
        ws[816 + j] = _nan_max(ws[816 + j], abs(tau1))  # PEAK[1], PEAK[1]
        ws[840 + j] = ws[840 + j] + tau1 * tau1  # TSQ[1], TSQ[1]
        ws[640 + j] = psi1  # PSI[1]
        tau2 = _clip(command2, tau_max)
        ws[596 + j] = tau2  # TAU[2]
        ws[820 + j] = _nan_max(ws[820 + j], abs(tau2))  # PEAK[2], PEAK[2]
        ws[844 + j] = ws[844 + j] + tau2 * tau2  # TSQ[2], TSQ[2]
        ws[644 + j] = psi2  # PSI[2]
        tau3 = _clip(command3, tau_max)
        ws[600 + j] = tau3  # TAU[3]
        ws[824 + j] = _nan_max(ws[824 + j], abs(tau3))  # PEAK[3], PEAK[3]
        ws[848 + j] = ws[848 + j] + tau3 * tau3  # TSQ[3], TSQ[3]
        ws[648 + j] = psi3  # PSI[3]
        tau4 = _clip(command4, tau_max)
        ws[604 + j] = tau4  # TAU[4]
        ws[828 + j] = _nan_max(ws[828 + j], abs(tau4))  # PEAK[4], PEAK[4]
        ws[852 + j] = ws[852 + j] + tau4 * tau4  # TSQ[4], TSQ[4]
        ws[652 + j] = psi4  # PSI[4]
        tau5 = _clip(command5, tau_max)
        ws[608 + j] = tau5  # TAU[5]
        ws[832 + j] = _nan_max(ws[832 + j], abs(tau5))  # PEAK[5], PEAK[5]
        ws[856 + j] = ws[856 + j] + tau5 * tau5  # TSQ[5], TSQ[5]
        ws[656 + j] = psi5  # PSI[5]
        if abs(command0) > tau_max or abs(command1) > tau_max or abs(command2) > tau_max or abs(command3) > tau_max or abs(command4) > tau_max or abs(command5) > tau_max:
            ws[868 + j] = ws[868 + j] + 1.0  # SAT, SAT
        if record and start + j < n:
            rec_X[k, start + j, 0] = ws[0 + j]  # X[0]
            rec_psi[k, start + j, 0] = psi0
            rec_tau[k, start + j, 0] = tau0
            rec_measured[k, start + j, 0] = m0
            rec_X[k, start + j, 1] = ws[4 + j]  # X[1]
            rec_psi[k, start + j, 1] = psi1
            rec_tau[k, start + j, 1] = tau1
            rec_measured[k, start + j, 1] = m1
            rec_X[k, start + j, 2] = ws[8 + j]  # X[2]
            rec_psi[k, start + j, 2] = psi2
            rec_tau[k, start + j, 2] = tau2
            rec_measured[k, start + j, 2] = m2
            rec_X[k, start + j, 3] = ws[12 + j]  # X[3]
            rec_psi[k, start + j, 3] = psi3
            rec_tau[k, start + j, 3] = tau3
            rec_measured[k, start + j, 3] = m3
            rec_X[k, start + j, 4] = ws[16 + j]  # X[4]
            rec_psi[k, start + j, 4] = psi4
            rec_tau[k, start + j, 4] = tau4
            rec_measured[k, start + j, 4] = m4
            rec_X[k, start + j, 5] = ws[20 + j]  # X[5]
            rec_psi[k, start + j, 5] = psi5
            rec_tau[k, start + j, 5] = tau5
            rec_measured[k, start + j, 5] = m5
    return alive, died


@njit(cache=True, error_model="numpy")
def _block_4(ws, scenarios, history, start, n, lane_scenario, p, table, controller, dt, gains, tracks, record,
           rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq,
           saturated):
    """The closed loop of lanes start…min(start + 4, n) - 1 over all K samples, a block of 4 lanes.

    The lanes past n are padding: copies of lane n - 1, computed and discarded, so that every
    pass runs over full blocks and a lane's bits never depend on its neighbours. scenarios: (4,)
    filled here with the block's lane -> scenario map; history: the block's delay line. The Coulomb
    pass runs only in a block with a lane that has Coulomb friction.
    """
    K = tracks.shape[1]
    friction = False
    for j in range(4):
        g = min(start + j, n - 1)
        s = lane_scenario[g]
        scenarios[j] = s
        for q in range(N_PARAMETERS):
            ws[(W_P + q) * 4 + j] = p[s, q]
        if p[s, P_COULOMB] != 0.0:
            friction = True
        for a in range(6):
            ws[(W_X + a) * 4 + j] = tracks[s, 0, X_REF, a]
            ws[(W_V + a) * 4 + j] = tracks[s, 0, XD_REF, a]
            ws[(W_XS + a) * 4 + j] = tracks[s, 0, X_REF, a]
            ws[(W_VS + a) * 4 + j] = tracks[s, 0, XD_REF, a]
            ws[(W_PSI + a) * 4 + j] = tracks[s, 0, PSI_REF, a]
            ws[(W_TAU + a) * 4 + j] = 0.0
            ws[(W_LAG + a) * 4 + j] = 0.0
            ws[(W_C0 + a) * 4 + j] = 0.0
            ws[(W_C1 + a) * 4 + j] = 0.0
            ws[(W_PEAK + a) * 4 + j] = 0.0
            ws[(W_TSQ + a) * 4 + j] = 0.0
            ws[(W_G0 + a) * 4 + j] = gains[0, g, a]
            ws[(W_G1 + a) * 4 + j] = gains[1, g, a]
            ws[(W_G2 + a) * 4 + j] = gains[2, g, a]
            ws[(W_G3 + a) * 4 + j] = gains[3, g, a]
        ws[W_COST * 4 + j] = 0.0
        ws[W_JSQ * 4 + j] = 0.0
        ws[W_ALIVE * 4 + j] = 1.0
        ws[W_KDIV * 4 + j] = K
        ws[W_SAT * 4 + j] = 0.0
    for k in range(K):
        _trig_4(ws)
        _prepare_4(ws)
        alive, died = _sample_4(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X,
                              rec_psi, rec_tau, rec_measured)
        if alive == 0 or k + 1 == K:
            break
        if died:
            # the lanes just pinned to the reference need their stage-1 kinematics anew
            _trig_4(ws)
            _prepare_4(ws)
        if friction:
            _coulomb_4(ws)
        _finish_4(ws)
        _rk_4(ws, 1, dt)
        for stage in range(2, 5):
            _trig_4(ws)
            _prepare_4(ws)
            if friction:
                _coulomb_4(ws)
            _finish_4(ws)
            _rk_4(ws, stage, dt)
    for j in range(min(4, n - start)):
        g = start + j
        cost_sum[g] = ws[W_COST * 4 + j]
        joint_sq_deg[g] = ws[W_JSQ * 4 + j]
        diverged_at[g] = int(ws[W_KDIV * 4 + j])
        saturated[g] = int(ws[W_SAT * 4 + j])
        for a in range(6):
            torque_peak[g, a] = ws[(W_PEAK + a) * 4 + j]
            torque_sq[g, a] = ws[(W_TSQ + a) * 4 + j]

# nogil: a worker renews its lease from another thread while a generation runs
@njit(parallel=True, nogil=True, cache=True, error_model="numpy")
def run_blocks(lane_scenario, p, table, controller, dt, gains, tracks, record, rec_X, rec_psi, rec_tau, rec_measured,
               cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq, saturated, blocks, first):
    """The closed loops of L lanes, each an individual on a scenario, in blocks of 8 or 4 lanes, one
    thread's blocks after each other and the threads in parallel.

    lane_scenario: (L,) int64, the scenario s of each lane; p: (S, N_PARAMETERS) the scenarios'
    parameters (PARAMETERS); table: (49,) fuzzy rule outputs; controller: one of the controller
    codes; dt: sample time [s]; gains: (N_GAINS, L, 6) each lane's gains in the controller's canonical
    order (unused rows 0); tracks: (S, K, R, 6) the scenarios' per-sample inputs (TRACKS, then the
    controller's rows of CONTROLLER_TRACKS);
    record: whether to fill rec_X, rec_psi, rec_tau, rec_measured (K, L, 6) (NaN-filled by the caller)
    or ignore them; blocks: (B, 2) int64, each block's first lane and width (8 or 4), thread t's
    blocks at rows first[t]…first[t + 1] - 1 (`sim.engines.compiled.schedule`). Outputs (filled):
    cost_sum, joint_sq_deg (L,), diverged_at (L,) int64, torque_peak, torque_sq (L, 6), saturated (L,)
    int64.
    """
    n = gains.shape[1]
    depth = 1  # of the delay line: the longest delay of the scenarios, plus one
    for s in range(p.shape[0]):
        depth = max(depth, int(p[s, P_DELAY_SAMPLES]) + 1)
    for thread in prange(first.shape[0] - 1):
        for b in range(first[thread], first[thread + 1]):
            start, width = blocks[b, 0], blocks[b, 1]
            end = min(start + width, n)
            ws = np.empty(WS_ROWS * width)
            scenarios = np.empty(width, dtype=np.int64)
            history = np.empty(depth * 6 * width)
            if width == 8:
                _block(ws, scenarios, history, start, end, lane_scenario, p, table, controller, dt, gains, tracks,
                       record, rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg, diverged_at,
                       torque_peak, torque_sq, saturated)
            else:
                _block_4(ws, scenarios, history, start, end, lane_scenario, p, table, controller, dt,
                         gains, tracks, record, rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg,
                         diverged_at, torque_peak, torque_sq, saturated)
