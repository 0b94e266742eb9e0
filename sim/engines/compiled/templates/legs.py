"""Templates of the stage passes that read the pose: `_trig` and `_prepare`, with the leg kinematics,
and `_coulomb`, the actuators' Coulomb friction.

`_prepare` writes, per lane, the six legs' closed-form inverse kinematics (`sim.kinematics`,
Eqs. 1-4), then the mass matrix, its Cholesky factor and the bias of `solve`. `_coulomb` adds
-τ_c tanh(ψ'/v) (`sim.actuator.friction_torque`) to the torque-like rhs T0 after it: the tanh is a
libm call, kept out of the vectorised stage pass, and a block without Coulomb friction skips it.
"""

from __future__ import annotations

from .layout import JIT, PARAMETERS, SAMPLE_PARAMETERS, Source, lanes, load_parameters, named, w
from .solve import emit_bias, emit_cholesky, emit_mass_matrix

ANGLES = ("roll", "pitch", "yaw")
TRIG_NAMES = ("cr", "sr", "cp", "sp", "cy", "sy")


def emit_trig(src: Source):
    src(f"@{JIT}")
    src(f"def {named('_trig')}(ws):")
    src.indent()
    src('"""cos and sin of roll, pitch, yaw of the stage pose XS into TRIG: the only libm calls of a stage."""')
    src(f"for j in range({lanes()}):")
    src.indent()
    for a, angle in enumerate(ANGLES):
        src(f"{angle} = {w('XS', 3 + a)}")
        src(f"{w('TRIG', 2 * a)} = math.cos({angle})")
        src(f"{w('TRIG', 2 * a + 1)} = math.sin({angle})")
    src.dedent()
    src.dedent()
    src()
    src()


def emit_prepare(src: Source):
    src(f"@{JIT}")
    src(f"def {named('_prepare')}(ws):")
    src.indent()
    src('"""Leg kinematics, mass matrix (Cholesky factor) and bias at the stage state (XS, VS).')
    src("")
    src("Everything of M_v (O'', α) = G - h + J_vᵀ (τ - b ψ') that does not depend on τ: CPS, SPS,")
    src("MARGIN, RHO2, JV, T0, RHS0, CHOL, CHOLINV, each lane with its own robot (rows P).")
    src("Out-of-reach legs give NaN, never an exception.")
    src('"""')
    src(f"for j in range({lanes()}):")
    src.indent()
    names = [name for name, _ in PARAMETERS if name not in SAMPLE_PARAMETERS]
    load_parameters(src, names)
    src("x = " + w("XS", 0))
    src("y = " + w("XS", 1))
    src("z = " + w("XS", 2))
    for a, name in enumerate(("vx", "vy", "vz", "roll_d", "pitch_d", "yaw_d")):
        src(f"{name} = {w('VS', a)}")
    for a, name in enumerate(TRIG_NAMES):
        src(f"{name} = {w('TRIG', a)}")
    src("# R = Rz(yaw) Ry(pitch) Rx(roll), in the operation order of sim.kinematics.rotation")
    src("R00 = cy * cp")
    src("R01 = cy * sp * sr - sy * cr")
    src("R02 = cy * sp * cr + sy * sr")
    src("R10 = sy * cp")
    src("R11 = sy * sp * sr + cy * cr")
    src("R12 = sy * sp * cr - cy * sr")
    src("R20 = -sp")
    src("R21 = cp * sr")
    src("R22 = cp * cr")
    src("# angular velocity ω = E θ'")
    src("omx = cy * cp * roll_d + (-sy) * pitch_d")
    src("omy = sy * cp * roll_d + cy * pitch_d")
    src("omz = (-sp) * roll_d + yaw_d")
    for i in range(6):
        emit_leg(src, i)
    emit_mass_matrix(src)
    emit_cholesky(src)
    emit_bias(src)
    src.dedent()
    src.dedent()
    src()
    src()


def emit_leg(src: Source, i: int):
    s = f"_{i}"
    src(f"# leg {i + 1}: closed-form inverse kinematics (sim.kinematics.leg_geometry), joint z of {{P}} is 0")
    src(f"rx{s} = R00 * px{i} + R01 * py{i}")
    src(f"ry{s} = R10 * px{i} + R11 * py{i}")
    src(f"rz{s} = R20 * px{i} + R21 * py{i}")
    src(f"dx{s} = x + rx{s}")
    src(f"dy{s} = y + ry{s}")
    src(f"dz{s} = (z + rz{s}) - h{i}")
    src(f"rho2{s} = dx{s} * dx{s} + dy{s} * dy{s}")
    src(f"c{s} = (rho2{s} + dz{s} * dz{s} + a_u2_minus_a_l2) / two_a_u")
    src(f"margin{s} = rho2{s} - c{s} * c{s}")
    src(f"root{s} = math.sqrt(margin{s})")
    src(f"cps{s} = (dx{s} * c{s} - dy{s} * root{s}) / rho2{s}")
    src(f"sps{s} = (dy{s} * c{s} + dx{s} * root{s}) / rho2{s}")
    src(f"{w('CPS', i)} = cps{s}")
    src(f"{w('SPS', i)} = sps{s}")
    src(f"{w('MARGIN', i)} = margin{s}")
    src(f"{w('RHO2', i)} = rho2{s}")
    src("# U_h = a_u (cos ψ, sin ψ, 0), w = dU/dψ = a_u (-sin ψ, cos ψ, 0), link l = S - U")
    src(f"uhx{s} = a_u * cps{s}")
    src(f"uhy{s} = a_u * sps{s}")
    src(f"wx{s} = -uhy{s}")
    src(f"wy{s} = uhx{s}")
    src(f"lx{s} = dx{s} - uhx{s}")
    src(f"ly{s} = dy{s} - uhy{s}")
    src(f"lz{s} = dz{s}")
    src(f"ilw{s} = 1.0 / (lx{s} * wx{s} + ly{s} * wy{s})")
    src("# row of J_v: [l, r × l] / (l · w)")
    src(f"J0{s} = lx{s} * ilw{s}")
    src(f"J1{s} = ly{s} * ilw{s}")
    src(f"J2{s} = lz{s} * ilw{s}")
    src(f"J3{s} = (ry{s} * lz{s} - rz{s} * ly{s}) * ilw{s}")
    src(f"J4{s} = (rz{s} * lx{s} - rx{s} * lz{s}) * ilw{s}")
    src(f"J5{s} = (rx{s} * ly{s} - ry{s} * lx{s}) * ilw{s}")
    for a in range(6):
        src(f"{w('JV', 6 * i + a)} = J{a}{s}")
    src("# Q = (k/2) J + (m_l/6) g with g = [w, r × w]: the leg adds J Qᵀ + Q Jᵀ to M")
    src(f"Q0{s} = k_half * J0{s} + coupling * wx{s}")
    src(f"Q1{s} = k_half * J1{s} + coupling * wy{s}")
    src(f"Q2{s} = k_half * J2{s}")
    src(f"Q3{s} = k_half * J3{s} - coupling * (rz{s} * wy{s})")
    src(f"Q4{s} = k_half * J4{s} + coupling * (rz{s} * wx{s})")
    src(f"Q5{s} = k_half * J5{s} + coupling * (rx{s} * wy{s} - ry{s} * wx{s})")
    src("# velocities (sim.kinematics.joint_acceleration_bias): S' = v + ω × r, ψ' = l·S' / l·w")
    src(f"ox{s} = omy * rz{s} - omz * ry{s}")
    src(f"oy{s} = omz * rx{s} - omx * rz{s}")
    src(f"oz{s} = omx * ry{s} - omy * rx{s}")
    src(f"sdx{s} = vx + ox{s}")
    src(f"sdy{s} = vy + oy{s}")
    src(f"sdz{s} = vz + oz{s}")
    src(f"psid{s} = (lx{s} * sdx{s} + ly{s} * sdy{s} + lz{s} * sdz{s}) * ilw{s}")
    src(f"{w('PSID', i)} = psid{s}")
    src(f"ldx{s} = sdx{s} - wx{s} * psid{s}")
    src(f"ldy{s} = sdy{s} - wy{s} * psid{s}")
    src(f"ldz{s} = sdz{s}")
    src(f"ax{s} = omy * oz{s} - omz * oy{s}")
    src(f"ay{s} = omz * ox{s} - omx * oz{s}")
    src(f"az{s} = omx * oy{s} - omy * ox{s}")
    src(f"psid2{s} = psid{s} * psid{s}")
    src("# velocity part of ψ'' and of the universal joint's acceleration a_U0 = w c - U_h ψ'²")
    src(
        f"cc{s} = (lx{s} * ax{s} + ly{s} * ay{s} + lz{s} * az{s} + (lx{s} * uhx{s} + ly{s} * uhy{s}) * psid2{s}"
        f" + (ldx{s} * ldx{s} + ldy{s} * ldy{s} + ldz{s} * ldz{s})) * ilw{s}"
    )
    src(f"aux{s} = wx{s} * cc{s} - uhx{s} * psid2{s}")
    src(f"auy{s} = wy{s} * cc{s} - uhy{s} * psid2{s}")
    src(f"{w('T0', i)} = -(b * psid{s}) - (k_joint * cc{s} + coupling * (wx{s} * ax{s} + wy{s} * ay{s}))")


def emit_coulomb(src: Source):
    src(f"@{JIT}")
    src(f"def {named('_coulomb')}(ws):")
    src.indent()
    src('"""Coulomb friction: T0 -= τ_c tanh(ψ\'/v) for each leg at the stage state (PSID), each lane with its')
    src("own τ_c and v (a lane without Coulomb friction subtracts 0, which changes no bit of T0).")
    src('"""')
    src(f"for j in range({lanes()}):")
    src.indent()
    load_parameters(src, ("coulomb", "coulomb_velocity"))
    for i in range(6):
        src(f"{w('T0', i)} = {w('T0', i)} - coulomb * math.tanh({w('PSID', i)} / coulomb_velocity)")
    src.dedent()
    src.dedent()
    src()
    src()
