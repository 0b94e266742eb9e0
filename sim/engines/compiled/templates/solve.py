"""Templates of the equations of motion (`sim.dynamics`): mass matrix, Cholesky, bias, the solve, RK4.

`emit_mass_matrix`, `emit_cholesky` and `emit_bias` write the torque-free part of
M_v (O'', α) = G - h + J_vᵀ (τ - b ψ') into `_prepare`; `_finish` adds the torque and solves;
`_rk` is the RK4 bookkeeping of `sim.engines.numpy.rk4_step`.
"""

from __future__ import annotations

from .layout import JIT, Source, lanes, named, w


def _tri(a, b):
    return (a, b) if a >= b else (b, a)


def emit_mass_matrix(src: Source):
    src("# platform with the six link ends folded in (Σ p_i = 0): inertia in {W}, I_w = R I Rᵀ")
    src("T00 = R00 * Ixx + R01 * Ixy + R02 * Ixz")
    src("T01 = R00 * Ixy + R01 * Iyy + R02 * Iyz")
    src("T02 = R00 * Ixz + R01 * Iyz + R02 * Izz")
    src("T10 = R10 * Ixx + R11 * Ixy + R12 * Ixz")
    src("T11 = R10 * Ixy + R11 * Iyy + R12 * Iyz")
    src("T12 = R10 * Ixz + R11 * Iyz + R12 * Izz")
    src("T20 = R20 * Ixx + R21 * Ixy + R22 * Ixz")
    src("T21 = R20 * Ixy + R21 * Iyy + R22 * Iyz")
    src("T22 = R20 * Ixz + R21 * Iyz + R22 * Izz")
    for a in range(3):
        for b in range(a + 1):
            src(f"Iw{a}{b} = T{a}0 * R{b}0 + T{a}1 * R{b}1 + T{a}2 * R{b}2")
    src("# lower triangle of M_v = blockdiag(m I, I_w) + Σ_i (J_i Q_iᵀ + Q_i J_iᵀ)")
    for a in range(6):
        for b in range(a + 1):
            if a < 3:
                base = "m_eff" if a == b else "0.0"
            elif b < 3:
                base = "0.0"
            else:
                ia, ib = _tri(a - 3, b - 3)
                base = f"Iw{ia}{ib}"
            terms = " + ".join(f"(J{a}_{i} * Q{b}_{i} + Q{a}_{i} * J{b}_{i})" for i in range(6))
            src(f"M{a}{b} = {base} + {terms}" if base != "0.0" else f"M{a}{b} = {terms}")


def emit_cholesky(src: Source):
    src("# Cholesky M = L Lᵀ (M is symmetric positive definite); reciprocals of the diagonal are kept")
    for i in range(6):
        for k in range(i + 1):
            acc = f"M{i}{k}" + "".join(f" - L{i}{m} * L{k}{m}" for m in range(k))
            if i == k:
                src(f"inv{i} = 1.0 / math.sqrt({acc})")
            else:
                src(f"L{i}{k} = ({acc}) * inv{k}")
    for i in range(6):
        for k in range(i):
            src(f"{w('CHOL', i * (i - 1) // 2 + k)} = L{i}{k}")
    for i in range(6):
        src(f"{w('CHOLINV', i)} = inv{i}")


def emit_bias(src: Source):
    src("# rhs without τ: gravity (only its z force: Σ r_i = 0) minus the platform-side bias, which is")
    src("# ω × I_w ω + the link ends' inertia forces m_l/6 a_U0 at the spherical joints")
    src("hx = Iw00 * omx + Iw10 * omy + Iw20 * omz")
    src("hy = Iw10 * omx + Iw11 * omy + Iw21 * omz")
    src("hz = Iw20 * omx + Iw21 * omy + Iw22 * omz")
    fx = " + ".join(f"aux_{i}" for i in range(6))
    fy = " + ".join(f"auy_{i}" for i in range(6))
    mx = " + ".join(f"rz_{i} * auy_{i}" for i in range(6))
    my = " + ".join(f"rz_{i} * aux_{i}" for i in range(6))
    mz = " + ".join(f"(rx_{i} * auy_{i} - ry_{i} * aux_{i})" for i in range(6))
    src(f"{w('RHS0', 0)} = -(coupling * ({fx}))")
    src(f"{w('RHS0', 1)} = -(coupling * ({fy}))")
    src(f"{w('RHS0', 2)} = gravity_force")
    src(f"{w('RHS0', 3)} = -(omy * hz - omz * hy) + coupling * ({mx})")
    src(f"{w('RHS0', 4)} = -(omz * hx - omx * hz) - coupling * ({my})")
    src(f"{w('RHS0', 5)} = -(omx * hy - omy * hx) - coupling * ({mz})")


def emit_finish(src: Source):
    src(f"@{JIT}")
    src(f"def {named('_finish')}(ws):")
    src.indent()
    src('"""Pose accelerations ACC of the stage under the held torque TAU: solve M_v (O\'\', α) = rhs')
    src("with the Cholesky factor, then θ'' = E⁻¹ (α - E' θ') (sim.kinematics.euler_rates_from_omega).")
    src('"""')
    src(f"for j in range({lanes()}):")
    src.indent()
    for i in range(6):
        src(f"s{i} = {w('TAU', i)} + {w('T0', i)}")
    for a in range(6):
        terms = " + ".join(f"{w('JV', 6 * i + a)} * s{i}" for i in range(6))
        src(f"r{a} = {w('RHS0', a)} + {terms}")
    for i in range(6):
        for k in range(i):
            src(f"L{i}{k} = {w('CHOL', i * (i - 1) // 2 + k)}")
        src(f"inv{i} = {w('CHOLINV', i)}")
    src("# forward substitution L y = r, then back substitution Lᵀ a = y")
    for i in range(6):
        acc = f"r{i}" + "".join(f" - L{i}{k} * y{k}" for k in range(i))
        src(f"y{i} = ({acc}) * inv{i}")
    for i in reversed(range(6)):
        acc = f"y{i}" + "".join(f" - L{k}{i} * a{k}" for k in range(i + 1, 6))
        src(f"a{i} = ({acc}) * inv{i}")
    src("cp = " + w("TRIG", 2))
    src("sp = " + w("TRIG", 3))
    src("cy = " + w("TRIG", 4))
    src("sy = " + w("TRIG", 5))
    src("roll_d = " + w("VS", 3))
    src("pitch_d = " + w("VS", 4))
    src("yaw_d = " + w("VS", 5))
    src("# E' θ' in the operation order of sim.kinematics.euler_rate_dot_times_rates")
    src("b0 = a3 - ((-sy * cp * yaw_d - cy * sp * pitch_d) * roll_d - cy * yaw_d * pitch_d)")
    src("b1 = a4 - ((cy * cp * yaw_d - sy * sp * pitch_d) * roll_d - sy * yaw_d * pitch_d)")
    src("b2 = a5 - (-cp * pitch_d * roll_d)")
    src("roll_dd = (cy * b0 + sy * b1) / cp")
    src(f"{w('ACC', 0)} = a0")
    src(f"{w('ACC', 1)} = a1")
    src(f"{w('ACC', 2)} = a2")
    src(f"{w('ACC', 3)} = roll_dd")
    src(f"{w('ACC', 4)} = -sy * b0 + cy * b1")
    src(f"{w('ACC', 5)} = b2 + sp * roll_dd")
    src.dedent()
    src.dedent()
    src()
    src()


def emit_rk(src: Source):
    src(f"@{JIT}")
    src(f"def {named('_rk')}(ws, stage, dt):")
    src.indent()
    src('"""RK4 bookkeeping after stage 1…4, in the operation order of sim.engines.numpy.rk4_step: the sums')
    src("SX, SV of k1 + 2 k2 + 2 k3 + k4, the next stage's state XS, VS, and after stage 4 the new X, V.")
    src('"""')
    src("half = 0.5 * dt")
    src("sixth = dt / 6.0")
    src("if stage == 1:")
    src.indent()
    src(f"for j in range({lanes()}):")
    src.indent()
    for a in range(6):
        src(f"{w('SX', a)} = {w('VS', a)}")
        src(f"{w('SV', a)} = {w('ACC', a)}")
        src(f"{w('XS', a)} = {w('X', a)} + half * {w('VS', a)}")
        src(f"{w('VS', a)} = {w('V', a)} + half * {w('ACC', a)}")
    src.dedent()
    src.dedent()
    src("elif stage == 2 or stage == 3:")
    src.indent()
    src("step = half if stage == 2 else dt")
    src(f"for j in range({lanes()}):")
    src.indent()
    for a in range(6):
        src(f"{w('SX', a)} = {w('SX', a)} + 2.0 * {w('VS', a)}")
        src(f"{w('SV', a)} = {w('SV', a)} + 2.0 * {w('ACC', a)}")
        src(f"{w('XS', a)} = {w('X', a)} + step * {w('VS', a)}")
        src(f"{w('VS', a)} = {w('V', a)} + step * {w('ACC', a)}")
    src.dedent()
    src.dedent()
    src("else:")
    src.indent()
    src(f"for j in range({lanes()}):")
    src.indent()
    for a in range(6):
        src(f"x_new = {w('X', a)} + sixth * ({w('SX', a)} + {w('VS', a)})")
        src(f"v_new = {w('V', a)} + sixth * ({w('SV', a)} + {w('ACC', a)})")
        src(f"{w('X', a)} = x_new")
        src(f"{w('V', a)} = v_new")
        src(f"{w('XS', a)} = x_new")
        src(f"{w('VS', a)} = v_new")
    src.dedent()
    src.dedent()
    src.dedent()
    src()
    src()
