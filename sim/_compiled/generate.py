"""Write `sim/_compiled/_kernel.py`, the numba kernel of the compiled engine.

Run `python -m sim._compiled.generate` after changing this file (`--check` only compares). The
kernel is generated rather than written by hand because its speed comes from straight-line code:
the six legs, the 6×6 mass matrix (lower triangle) and its Cholesky solve are unrolled into one
loop body over the lanes of a block, which LLVM vectorises across individuals. Writing that by
hand would be a thousand lines of index bookkeeping; here every leg is one template.

Layout of the generated kernel (see the module docstring it writes):
- a block is `LANES` individuals; its whole state lives in one flat float64 workspace `ws` of
  `WS_SIZE` values, quantity q of lane j at `ws[q * LANES + j]`. All offsets are literals, so LLVM
  proves the loads and stores of a pass independent and vectorises without runtime alias checks;
- per RK4 stage four passes run over the lanes: `_trig` (sin/cos of roll, pitch, yaw: libm calls,
  kept out of the vectorised loops), `_prepare` (leg kinematics, mass matrix, its Cholesky factor
  and the bias: everything that does not depend on the torque), `_finish` (add the torque, solve,
  Euler-angle accelerations) and `_rk` (the RK4 bookkeeping);
- once per sample `_sample` (scalar per lane: atan2 for ψ, the divergence test, cost sums and the
  controller) computes the torque held over the next step.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

LANES = 8
"""Individuals per block: one AVX-512 register or two AVX2 registers of float64."""

KERNEL_PATH = Path(__file__).with_name("_kernel.py")

# ------------------------------------------------------------------------------------ layouts
# The robot as a flat parameter vector: name -> meaning. `sim._compiled.robot_parameters` fills it.
PARAMETERS = (
    ("a_u", "arm length [m]"),
    ("a_u2_minus_a_l2", "a_u² - a_l² [m²]"),
    ("two_a_u", "2 a_u [m]"),
    *((f"h{i}", f"height of arm {i + 1}'s plane [m]") for i in range(6)),
    *((f"px{i}", f"x of spherical joint {i + 1} in {{P}} [m]") for i in range(6)),
    *((f"py{i}", f"y of spherical joint {i + 1} in {{P}} [m] (z is 0)") for i in range(6)),
    ("m_eff", "platform mass plus the six link ends m_l/3 at the spherical joints [kg]"),
    *(
        (f"I{a}{b}", f"inertia {a}{b} of the platform plus those point masses, about the centroid in {{P}} [kg·m²]")
        for a, b in ("xx", "yy", "zz", "xy", "xz", "yz")
    ),
    ("k_joint", "arm inertia plus the link end m_l/3 at the universal joint, m_u a_u²/3 + J_m + m_l a_u²/3 [kg·m²]"),
    ("k_half", "k_joint / 2 [kg·m²]"),
    ("coupling", "m_l / 6, the coupling of a link's two ends [kg]"),
    ("b", "viscous friction [N·m·s/rad]"),
    ("gravity_force", "-(m_p + 3 m_l) g, the z force of gravity on the platform and the link ends [N]"),
    ("tau_max", "torque limit [N·m] (inf: none)"),
)

# The workspace: name -> number of rows (each row is LANES values).
SLOTS = (
    ("X", 6, "pose at the current sample [m, rad]"),
    ("V", 6, "pose rates at the current sample [m/s, rad/s]"),
    ("XS", 6, "pose at which the current RK4 stage is evaluated"),
    ("VS", 6, "pose rates of the current RK4 stage"),
    ("SX", 6, "RK4 running sum k1 + 2 k2 + 2 k3 + k4 of the pose rates"),
    ("SV", 6, "RK4 running sum of the pose accelerations"),
    ("TRIG", 6, "cos, sin of roll, pitch, yaw of XS"),
    ("CPS", 6, "cos ψ of the legs at XS"),
    ("SPS", 6, "sin ψ"),
    ("MARGIN", 6, "ρ² - c² [m²]; negative: out of reach"),
    ("RHO2", 6, "ρ² [m²]"),
    ("JV", 36, "twist Jacobian J_v, row i (leg) times column a (twist component)"),
    ("T0", 6, "-(b ψ' + the joint-side bias) of each leg [N·m]: the torque-like part of the rhs"),
    ("RHS0", 6, "gravity minus the platform-side bias [N, N·m]"),
    ("CHOL", 15, "strictly lower Cholesky factor of the mass matrix, row-major"),
    ("CHOLINV", 6, "reciprocals of the factor's diagonal"),
    ("ACC", 6, "pose accelerations of the current stage"),
    ("TAU", 6, "applied (clipped) torque held over the step [N·m]"),
    ("PSI", 6, "true joint angles at the last sample, unwrapped [rad]"),
    ("C0", 6, "controller state: e(k-1) (pid, fic) or ê (observer)"),
    ("C1", 6, "controller state: Σ e (pid) or ê' (observer)"),
    ("G0", 6, "gain 1 of the controller (canonical order, per joint)"),
    ("G1", 6, "gain 2"),
    ("G2", 6, "gain 3"),
    ("G3", 6, "gain 4"),
    ("COST", 1, "running Σ of Eq. 12"),
    ("JSQ", 1, "running Σ of squared joint errors [deg²]"),
    ("PEAK", 6, "max |τ| [N·m]"),
    ("TSQ", 6, "Σ τ² [N²·m²]"),
    ("ALIVE", 1, "1 while the lane's loop has not diverged, else 0"),
    ("KDIV", 1, "sample of divergence (K if none), as a float"),
)

CONTROLLER_CODES = (
    ("PID", "pid"),
    ("FIC_POSITIONAL", "fic, positional"),
    ("FIC_INCREMENTAL", "fic, incremental"),
    ("OBSERVER", "observer_pd and model_based"),
)


def _offsets():
    offsets, row = {}, 0
    for name, rows, _ in SLOTS:
        offsets[name] = row
        row += rows
    return offsets, row


OFFSETS, ROWS = _offsets()
PARAM_INDEX = {name: i for i, (name, _) in enumerate(PARAMETERS)}


def w(slot: str, row: int = 0) -> str:
    """Source text of lane j's element of row `row` of a workspace slot: a literal offset plus j."""
    return f"ws[{(OFFSETS[slot] + row) * LANES} + j]"


_LITERAL_ACCESS = re.compile(r"ws\[(\d+) \+ j\]")


def _slot_name(offset: int) -> str:
    row = offset // LANES
    for name, rows, _ in SLOTS:
        if OFFSETS[name] <= row < OFFSETS[name] + rows:
            return f"{name}[{row - OFFSETS[name]}]" if rows > 1 else name
    raise ValueError(f"offset {offset} is outside the workspace")


class Source:
    """Lines of Python source with indentation; a line with up to three literal workspace accesses
    is annotated with the quantities they address, so the generated code stays readable."""

    def __init__(self):
        self.lines: list[str] = []
        self.depth = 0

    def __call__(self, text: str = ""):
        for line in text.splitlines() or [""]:
            offsets = [int(m) for m in _LITERAL_ACCESS.findall(line)]
            if 1 <= len(offsets) <= 3 and "#" not in line:
                line += "  # " + ", ".join(_slot_name(offset) for offset in offsets)
            self.lines.append(("    " * self.depth + line) if line else "")

    def indent(self):
        self.depth += 1

    def dedent(self):
        self.depth -= 1

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _load_parameters(src: Source, names):
    # parameters are read into locals before the lane loop: loads from `p` inside the loop could
    # alias the workspace stores as far as LLVM knows, and would block vectorisation
    for name in names:
        src(f"{name} = p[{PARAM_INDEX[name]}]")


JIT = 'njit(cache=True, error_model="numpy")'

# ------------------------------------------------------------------------------------ passes
ANGLES = ("roll", "pitch", "yaw")
TRIG_NAMES = ("cr", "sr", "cp", "sp", "cy", "sy")


def _emit_trig(src: Source):
    src(f"@{JIT}")
    src("def _trig(ws):")
    src.indent()
    src('"""cos and sin of roll, pitch, yaw of the stage pose XS into TRIG: the only libm calls of a stage."""')
    src(f"for j in range({LANES}):")
    src.indent()
    for a, angle in enumerate(ANGLES):
        src(f"{angle} = {w('XS', 3 + a)}")
        src(f"{w('TRIG', 2 * a)} = math.cos({angle})")
        src(f"{w('TRIG', 2 * a + 1)} = math.sin({angle})")
    src.dedent()
    src.dedent()
    src()
    src()


def _emit_prepare(src: Source):
    src(f"@{JIT}")
    src("def _prepare(ws, p):")
    src.indent()
    src('"""Leg kinematics, mass matrix (Cholesky factor) and bias at the stage state (XS, VS).')
    src("")
    src("Everything of M_v (O'', α) = G - h + J_vᵀ (τ - b ψ') that does not depend on τ: CPS, SPS,")
    src("MARGIN, RHO2, JV, T0, RHS0, CHOL, CHOLINV. Out-of-reach legs give NaN, never an exception.")
    src('"""')
    names = [name for name, _ in PARAMETERS if name != "tau_max"]  # tau_max is the controller's
    _load_parameters(src, names)
    src(f"for j in range({LANES}):")
    src.indent()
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
        _emit_leg(src, i)
    _emit_mass_matrix(src)
    _emit_cholesky(src)
    _emit_bias(src)
    src.dedent()
    src.dedent()
    src()
    src()


def _emit_leg(src: Source, i: int):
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


def _tri(a, b):
    return (a, b) if a >= b else (b, a)


def _emit_mass_matrix(src: Source):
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


def _emit_cholesky(src: Source):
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


def _emit_bias(src: Source):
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


def _emit_finish(src: Source):
    src(f"@{JIT}")
    src("def _finish(ws):")
    src.indent()
    src('"""Pose accelerations ACC of the stage under the held torque TAU: solve M_v (O\'\', α) = rhs')
    src("with the Cholesky factor, then θ'' = E⁻¹ (α - E' θ') (sim.kinematics.euler_rates_from_omega).")
    src('"""')
    src(f"for j in range({LANES}):")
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


def _emit_rk(src: Source):
    src(f"@{JIT}")
    src("def _rk(ws, stage, dt):")
    src.indent()
    src('"""RK4 bookkeeping after stage 1…4, in the operation order of sim.simulate.rk4_step: the sums')
    src("SX, SV of k1 + 2 k2 + 2 k3 + k4, the next stage's state XS, VS, and after stage 4 the new X, V.")
    src('"""')
    src("half = 0.5 * dt")
    src("sixth = dt / 6.0")
    src("if stage == 1:")
    src.indent()
    src(f"for j in range({LANES}):")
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
    src(f"for j in range({LANES}):")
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
    src(f"for j in range({LANES}):")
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


def _squared_sum(terms):
    """Σ d_i² left to right, as sim.simulate.squared_sum."""
    return " + ".join(f"{t} * {t}" for t in terms)


def _emit_sample(src: Source):
    src(f"@{JIT}")
    src("def _sample(ws, k, start, n, controller, dt, tau_max, table, X_ref, Xd_ref, psi_ref, noise, feedforward,")
    src("            record, rec_X, rec_psi, rec_tau):")
    src.indent()
    src('"""Sample k of the closed loop for each lane (sim.simulate.run_numpy, steps 1-3).')
    src("")
    src("From the stage-1 kinematics at X (CPS, SPS, MARGIN, RHO2): the true ψ(k) unwrapped against")
    src("ψ(k-1), the divergence test, the cost sums, the controller and the clipped torque TAU. A lane")
    src("that diverges records k in KDIV; from then on its state is pinned to the reference with zero")
    src("torque so that it computes only finite, harmless numbers. Lanes start..start+LANES-1 are")
    src("individuals start…; those ≥ n are padding and record nothing.")
    src("Returns (lanes alive, lanes that diverged at this sample).")
    src('"""')
    src("alive = 0")
    src("died = 0")
    src(f"for j in range({LANES}):")
    src.indent()
    src(f"if {w('ALIVE')} == 0.0:")
    src.indent()
    src("_pin(ws, j, k, X_ref, Xd_ref)")
    src("continue")
    src.dedent()
    for i in range(6):
        src(f"prev{i} = {w('PSI', i)}")
        src(f"d{i} = math.atan2({w('SPS', i)}, {w('CPS', i)}) - prev{i} + PI")
        src(f"psi{i} = prev{i} + ((d{i} - TWO_PI * math.floor(d{i} / TWO_PI)) - PI)")
        src(f"je{i} = psi_ref[k, {i}] - psi{i}")
    conditions = []
    for slot in ("X", "V"):
        conditions += [f"math.isfinite({w(slot, a)})" for a in range(6)]
    conditions += [f"{w('MARGIN', i)} >= 0.0" for i in range(6)]
    conditions += [f"{w('RHO2', i)} > 0.0" for i in range(6)]
    conditions += [f"abs(je{i}) <= PI" for i in range(6)]
    src("ok = (")
    src.indent()
    for c in conditions[:-1]:
        src(f"{c} and")
    src(conditions[-1])
    src.dedent()
    src(")")
    src("if not ok:")
    src.indent()
    src(f"{w('ALIVE')} = 0.0")
    src(f"{w('KDIV')} = k")
    src("died += 1")
    src("_pin(ws, j, k, X_ref, Xd_ref)")
    src("continue")
    src.dedent()
    src("alive += 1")
    src("# Eq. 12 and the e_MS sum: squared_sum(joint) + squared_sum(pose), each left to right")
    for a in range(6):
        src(f"pe{a} = X_ref[k, {a}] - {w('X', a)}")
    src(
        f"{w('COST')} = {w('COST')} + (({_squared_sum([f'je{i}' for i in range(6)])})"
        f" + ({_squared_sum([f'pe{a}' for a in range(6)])}))"
    )
    for i in range(6):
        src(f"jd{i} = je{i} * RAD_TO_DEG")
    src(f"{w('JSQ')} = {w('JSQ')} + ({_squared_sum([f'jd{i}' for i in range(6)])})")
    for i in range(6):
        src(f"e{i} = psi_ref[k, {i}] - (psi{i} + noise[k, {i}])")
    src("if controller == PID:")
    src.indent()
    for i in range(6):
        src(f"ep = e{i} if k == 0 else {w('C0', i)}")
        src(f"integral = {w('C1', i)} + e{i}")
        src(f"{w('C1', i)} = integral")
        src(f"{w('C0', i)} = e{i}")
        src(f"u{i} = {w('G0', i)} * e{i} + {w('G1', i)} * (dt * integral) + {w('G2', i)} * ((e{i} - ep) / dt)")
    src.dedent()
    src("elif controller == OBSERVER:")
    src.indent()
    for i in range(6):
        src(f"e_hat = {w('C0', i)}")
        src(f"e_hat_rate = {w('C1', i)}")
        src(f"u{i} = {w('G0', i)} * e_hat + {w('G1', i)} * e_hat_rate")
        src(f"innovation = e{i} - e_hat")
        src(f"{w('C0', i)} = e_hat + dt * (e_hat_rate + {w('G3', i)} * innovation)")
        src(f"{w('C1', i)} = e_hat_rate + dt * ({w('G2', i)} * innovation)")
    src.dedent()
    src("else:")
    src.indent()
    for i in range(6):
        src(f"ep = e{i} if k == 0 else {w('C0', i)}")
        src(f"{w('C0', i)} = e{i}")
        src(
            f"u{i} = {w('G2', i)} * _fuzzy(_clip({w('G0', i)} * e{i}, 1.0), "
            f"_clip({w('G1', i)} * ((e{i} - ep) / dt), 1.0), table)"
        )
        src("if controller == FIC_INCREMENTAL:")
        src.indent()
        src(f"u{i} = {w('TAU', i)} + u{i}")
        src.dedent()
    src.dedent()
    for i in range(6):
        src(f"tau{i} = _clip(u{i} + feedforward[k, {i}], tau_max)")
        src(f"{w('TAU', i)} = tau{i}")
        src(f"{w('PEAK', i)} = _nan_max({w('PEAK', i)}, abs(tau{i}))")
        src(f"{w('TSQ', i)} = {w('TSQ', i)} + tau{i} * tau{i}")
        src(f"{w('PSI', i)} = psi{i}")
    src("if record and start + j < n:")
    src.indent()
    for i in range(6):
        src(f"rec_X[k, start + j, {i}] = {w('X', i)}")
        src(f"rec_psi[k, start + j, {i}] = psi{i}")
        src(f"rec_tau[k, start + j, {i}] = tau{i}")
    src.dedent()
    src.dedent()
    src("return alive, died")
    src.dedent()
    src()
    src()


HELPERS = '''
@{jit}
def _pin(ws, j, k, X_ref, Xd_ref):
    """Hold a diverged lane j at the reference state of sample k with zero torque: its numbers stay
    finite (no NaN, inf or subnormal slows the block down) and are never reported."""
    for a in range(6):
        ws[(W_X + a) * LANES + j] = X_ref[k, a]
        ws[(W_XS + a) * LANES + j] = X_ref[k, a]
        ws[(W_V + a) * LANES + j] = Xd_ref[k, a]
        ws[(W_VS + a) * LANES + j] = Xd_ref[k, a]
        ws[(W_TAU + a) * LANES + j] = 0.0


@{jit}
def _clip(value, limit):
    """value clipped to [-limit, limit]; NaN stays NaN, as with numpy.clip."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@{jit}
def _nan_max(peak, value):
    """max(peak, value) that keeps a NaN once it appeared, as numpy.maximum."""
    if value > peak or value != value:
        return value
    return peak


@{jit}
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
'''


def _emit_block(src: Source):
    gains = ", ".join(f"G{g}" for g in range(4))
    src(f'''@{JIT}
def _block(ws, start, n, p, table, controller, dt, gains, X_ref, Xd_ref, psi_ref, noise, feedforward,
           record, rec_X, rec_psi, rec_tau, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq):
    """The closed loop of individuals start…min(start + LANES, n) - 1 over all K samples.

    The lanes past n are padding: copies of individual n - 1, computed and discarded, so that every
    pass runs over full blocks and a lane's bits never depend on its neighbours.
    """
    K = X_ref.shape[0]
    for j in range({LANES}):
        g = min(start + j, n - 1)
        for a in range(6):
            ws[(W_X + a) * LANES + j] = X_ref[0, a]
            ws[(W_V + a) * LANES + j] = Xd_ref[0, a]
            ws[(W_XS + a) * LANES + j] = X_ref[0, a]
            ws[(W_VS + a) * LANES + j] = Xd_ref[0, a]
            ws[(W_PSI + a) * LANES + j] = psi_ref[0, a]
            ws[(W_TAU + a) * LANES + j] = 0.0
            ws[(W_C0 + a) * LANES + j] = 0.0
            ws[(W_C1 + a) * LANES + j] = 0.0
            ws[(W_PEAK + a) * LANES + j] = 0.0
            ws[(W_TSQ + a) * LANES + j] = 0.0
            ws[(W_G0 + a) * LANES + j] = gains[0, g, a]
            ws[(W_G1 + a) * LANES + j] = gains[1, g, a]
            ws[(W_G2 + a) * LANES + j] = gains[2, g, a]
            ws[(W_G3 + a) * LANES + j] = gains[3, g, a]
        ws[W_COST * LANES + j] = 0.0
        ws[W_JSQ * LANES + j] = 0.0
        ws[W_ALIVE * LANES + j] = 1.0
        ws[W_KDIV * LANES + j] = K
    tau_max = p[{PARAM_INDEX["tau_max"]}]
    for k in range(K):
        _trig(ws)
        _prepare(ws, p)
        alive, died = _sample(ws, k, start, n, controller, dt, tau_max, table, X_ref, Xd_ref, psi_ref, noise,
                              feedforward, record, rec_X, rec_psi, rec_tau)
        if alive == 0 or k + 1 == K:
            break
        if died:
            # the lanes just pinned to the reference need their stage-1 kinematics anew
            _trig(ws)
            _prepare(ws, p)
        _finish(ws)
        _rk(ws, 1, dt)
        for stage in range(2, 5):
            _trig(ws)
            _prepare(ws, p)
            _finish(ws)
            _rk(ws, stage, dt)
    for j in range(min({LANES}, n - start)):
        g = start + j
        cost_sum[g] = ws[W_COST * LANES + j]
        joint_sq_deg[g] = ws[W_JSQ * LANES + j]
        diverged_at[g] = int(ws[W_KDIV * LANES + j])
        for a in range(6):
            torque_peak[g, a] = ws[(W_PEAK + a) * LANES + j]
            torque_sq[g, a] = ws[(W_TSQ + a) * LANES + j]


# nogil: a worker renews its lease from another thread while a generation runs
@njit(parallel=True, nogil=True, cache=True, error_model="numpy")
def run_blocks(p, table, controller, dt, gains, X_ref, Xd_ref, psi_ref, noise, feedforward,
               record, rec_X, rec_psi, rec_tau, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq):
    """The closed loop of N individuals, blocks of LANES in parallel (one task per block).

    p: (N_PARAMETERS,) robot parameters (PARAMETERS); table: (49,) fuzzy rule outputs;
    controller: one of the controller codes; dt: sample time [s]; gains: (4, N, 6) in the
    controller's canonical order (unused rows 0); X_ref, Xd_ref, psi_ref, noise, feedforward: (K, 6);
    record: whether to fill rec_X, rec_psi, rec_tau (K, N, 6) (NaN-filled by the caller) or
    ignore them. Outputs (filled): cost_sum, joint_sq_deg (N,), diverged_at (N,) int64,
    torque_peak, torque_sq (N, 6).
    """
    n = gains.shape[1]
    for block in prange((n + {LANES} - 1) // {LANES}):
        ws = np.empty(WS_SIZE)
        _block(ws, block * {LANES}, n, p, table, controller, dt, gains, X_ref, Xd_ref, psi_ref, noise, feedforward,
               record, rec_X, rec_psi, rec_tau, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq)
''')
    del gains


def render() -> str:
    """The text of `_kernel.py`."""
    src = Source()
    src("# GENERATED FILE - do not edit. Written by sim/_compiled/generate.py; rerun")
    src("# `python -m sim._compiled.generate` after changing the generator (a test checks they agree).")
    src('"""The numba kernel of the compiled engine (generated; see sim/_compiled/generate.py).')
    src("")
    src(f"Blocks of LANES = {LANES} individuals; a block's state is one flat float64 workspace, quantity q")
    src("of lane j at ws[q * LANES + j] (offsets W_*). Each pass is one loop over the lanes with")
    src("straight-line code, vectorised across individuals; no value ever crosses lanes.")
    src('"""')
    src()
    src("import math")
    src()
    src("import numpy as np")
    src("from numba import njit, prange")
    src()
    src(f"LANES = {LANES}")
    src("PI = math.pi")
    src("TWO_PI = 2.0 * math.pi")
    src("RAD_TO_DEG = 180.0 / math.pi")
    src()
    src("# controller codes")
    for code, (name, meaning) in enumerate(CONTROLLER_CODES):
        src(f"{name} = {code}  # {meaning}")
    src()
    src("# robot parameter vector p: index, name")
    src("PARAMETERS = (")
    for name, meaning in PARAMETERS:
        src(f'    "{name}",  # {meaning}')
    src(")")
    src(f"N_PARAMETERS = {len(PARAMETERS)}")
    src()
    src("# workspace rows (each LANES values): first row of each quantity")
    for name, rows, meaning in SLOTS:
        src(f"W_{name} = {OFFSETS[name]}  # {rows} rows: {meaning}")
    src(f"WS_ROWS = {ROWS}")
    src("WS_SIZE = WS_ROWS * LANES")
    src(HELPERS.format(jit=JIT))
    src()
    _emit_trig(src)
    _emit_prepare(src)
    _emit_finish(src)
    _emit_rk(src)
    _emit_sample(src)
    _emit_block(src)
    text = src.text()
    while text.endswith("\n\n"):
        text = text[:-1]
    return text


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report whether _kernel.py is up to date")
    args = parser.parse_args(argv)
    text = render()
    current = KERNEL_PATH.read_text() if KERNEL_PATH.exists() else None
    if args.check:
        if current != text:
            print(f"{KERNEL_PATH} is out of date: run python -m sim._compiled.generate", file=sys.stderr)
            return 1
        return 0
    if current != text:
        KERNEL_PATH.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
