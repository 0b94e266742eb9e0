"""The kernel's layouts (scenario parameters, tracks, workspace slots, controller codes) and `Source`, the
text it is written into.

What a scenario gives the kernel is laid out in two tables, so that a new plant or sensor property is
one row: `PARAMETERS`, the constants of a scenario (one vector per scenario, copied into every lane
of that scenario), and `TRACKS`, the per-sample inputs of a scenario (rows of 6 values per sample:
the reference, the noise, and the controllers' tracks, which come from their declarations in
`sim.controllers`). A block of lanes may mix scenarios: every pass reads a lane's parameters from
its own rows. The controllers' codes, their state rows and gain rows are sized from
`sim.controllers.registry` too: a controller may have any number of gains and states.

`Expr` and `Terms` let a definition written for numpy arrays (the cost of `sim.cost`, the
controllers' laws) be called on symbols, so the kernel's code is that very definition written out.
"""

from __future__ import annotations

import contextlib
import re

from ....controllers.registry import REGISTRY

LANES = 8
"""Individuals per block: one AVX-512 register or two AVX2 registers of float64."""

NARROW_LANES = 4
"""Individuals per narrow block: the few lanes past the last full block, and a full block's worth split
in two where the threads' shares would otherwise differ by a block (`sim.engines.compiled.schedule`).
The kernel's passes are written out for both widths; a lane's arithmetic is the same in either."""

_widths = [LANES]


@contextlib.contextmanager
def block_width(lanes: int):
    """Within it, the templates write the passes of blocks of `lanes` lanes (`lanes()`, `named`)."""
    _widths.append(lanes)
    try:
        yield
    finally:
        _widths.pop()


def lanes() -> int:
    """The lanes of the blocks whose passes are being written (`LANES` unless inside `block_width`)."""
    return _widths[-1]


def named(function: str) -> str:
    """The name of a lane-wide function for the width being written: `function` for full blocks,
    `function_4` for blocks of 4 lanes."""
    return function if lanes() == LANES else f"{function}_{lanes()}"


# A scenario's constants as a flat parameter vector: name -> meaning. `sim.engines.compiled.robot_parameters`
# fills it from the plant.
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
    ("coulomb", "Coulomb friction τ_c [N·m] (0: none), read by the _coulomb pass"),
    ("coulomb_velocity", "its velocity scale v [rad/s]: the friction is τ_c tanh(ψ'/v)"),
    ("tau_max", "torque limit [N·m] (inf: none)"),
    ("lag", "exp(-T_s/T) of the actuator lag on the command (0: none)"),
    ("encoder_resolution", "step of the encoder the measured angle is rounded to [rad] (0: none)"),
    ("delay_samples", "measurement delay d [samples], as a float"),
)

SAMPLE_PARAMETERS = ("coulomb", "coulomb_velocity", "tau_max", "lag", "encoder_resolution", "delay_samples")
"""The parameters the stage pass `_prepare` does not read (the friction pass, `_sample` and `_block` do)."""

# A scenario's per-sample inputs of every loop, each (K, 6) at tracks[s, k, TRACK, :]: kernel name, the
# `Prepared` field it is read from, meaning.
TRACKS = (
    ("X_REF", "X_ref", "reference pose [m, rad]"),
    ("XD_REF", "Xd_ref", "reference pose rates [m/s, rad/s]"),
    ("PSI_REF", "psi_ref", "reference joint angles, unwrapped [rad]"),
    ("NOISE", "noise", "sensor noise on the measured joint angles [rad]"),
)


def _controller_tracks():
    """Per controller, its tracks (`Prepared.tracks`) in the rows after `TRACKS`, in its declaration's
    order: (kernel name, name, rows, first row, meaning); a (6, 6) track is six rows, row r its matrix's
    row r. One controller runs per call, so the controllers' rows overlap: a call's tracks array holds
    its controller's rows only, and the paper's four keep the layout they had before there were more."""
    out = {}
    for controller, definition in REGISTRY.items():
        entries, row = [], len(TRACKS)
        for name, track in definition.tracks.items():
            rows = 1 if len(track.shape) == 1 else track.shape[0]
            entries.append((f"{controller}_{name}".upper(), name, rows, row, track.meaning))
            row += rows
        out[controller] = tuple(entries)
    return out


CONTROLLER_TRACKS = _controller_tracks()
"""controller -> its tracks at tracks[s, k, FIRST + r, :], after the scenario's `TRACKS`."""

N_TRACKS = len(TRACKS) + max(sum(rows for _, _, rows, _, _ in tracks) for tracks in CONTROLLER_TRACKS.values())
"""The most track rows of any controller's call."""

N_STATES = max(len(definition.states) for definition in REGISTRY.values())
"""State rows C0… of a lane: the most states of any controller (a controller's state r is row Cr)."""

N_GAINS = max(len(definition.gains) for definition in REGISTRY.values())
"""Gain rows G0… of a lane: the most gains of any controller, in its canonical order."""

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
    ("PSID", 6, "ψ' of the legs at (XS, VS) [rad/s], for the Coulomb friction"),
    ("JV", 36, "twist Jacobian J_v, row i (leg) times column a (twist component)"),
    ("T0", 6, "-(b ψ' + τ_c tanh(ψ'/v) + the joint-side bias) of each leg [N·m]: the torque-like part of the rhs"),
    ("RHS0", 6, "gravity minus the platform-side bias [N, N·m]"),
    ("CHOL", 15, "strictly lower Cholesky factor of the mass matrix, row-major"),
    ("CHOLINV", 6, "reciprocals of the factor's diagonal"),
    ("ACC", 6, "pose accelerations of the current stage"),
    ("TAU", 6, "applied (clipped) torque held over the step [N·m]"),
    ("LAG", 6, "the actuator lag's output y(k-1), before the clip [N·m]"),
    ("PSI", 6, "true joint angles at the last sample, unwrapped [rad]"),
    *(
        (f"C{r}", 6, f"controller state {r + 1} (in the order of its declaration's states, per joint)")
        for r in range(N_STATES)
    ),
    *((f"G{r}", 6, f"gain {r + 1} of the controller (canonical order, per joint)") for r in range(N_GAINS)),
    ("COST", 1, "running Σ of Eq. 12"),
    ("JSQ", 1, "running Σ of squared joint errors [deg²]"),
    ("PEAK", 6, "max |τ| [N·m]"),
    ("TSQ", 6, "Σ τ² [N²·m²]"),
    ("ALIVE", 1, "1 while the lane's loop has not diverged, else 0"),
    ("KDIV", 1, "sample of divergence (K if none), as a float"),
    ("SAT", 1, "samples whose command was clipped (sim.cost.sample_saturated), as a float"),
    ("P", len(PARAMETERS), "the lane's scenario parameters, in the order of PARAMETERS"),
)

CONTROLLER_CODES = tuple(
    ((f"{name}_{form}" if form else name).upper(), name, form)
    for name, definition in REGISTRY.items()
    for form in definition.forms or ("",)
)
"""One code per controller and form: (kernel name, controller, form or ""); the code is its index."""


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
    return f"ws[{(OFFSETS[slot] + row) * lanes()} + j]"


_LITERAL_ACCESS = re.compile(r"ws\[(\d+) \+ j\]")


def _slot_name(offset: int) -> str:
    row = offset // lanes()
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


def track(name: str, index, row=None) -> str:
    """Source text of lane j's value of a track (`TRACKS`, `CONTROLLER_TRACKS`) at sample k, column `index`
    (row `row` of a matrix track)."""
    first = name if row is None else f"{name} + {row}"
    return f"tracks[s, k, {first}, {index}]"


def load_parameters(src: Source, names):
    # inside the lane loop, from the lane's own rows P of the workspace: a block may mix scenarios,
    # and literal workspace offsets keep the loads contiguous across lanes and free of aliasing
    # doubts, so the pass still vectorises
    for name in names:
        src(f"{name} = {w('P', PARAM_INDEX[name])}")


JIT = 'njit(cache=True, error_model="numpy")'
INLINE_JIT = 'njit(cache=True, error_model="numpy", inline="always")'
"""A helper numba inlines into its callers itself (so LLVM's heuristics do not decide it)."""


_SUMS = ("+", "-")


def operand(value) -> Expr | None:
    """An `Expr` as is, a Python number as its literal; None for anything else."""
    if isinstance(value, Expr):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Expr(repr(float(value)))
    return None


class Expr:
    """Source text of an arithmetic expression, built by running `+ - * /` on symbols and numbers.

    The text keeps the evaluation order of the Python that built it: an operand is bracketed
    where the order needs it (a sum or difference on the right of `+` or `-`, anything but a symbol
    on the right of `*` or `/`, a sum or difference on the left of `*` or `/`), and both sums of a
    sum of two sums are, which shows the two groups. A call or a conditional is one symbol.
    """

    def __init__(self, text: str, operator: str | None = None):
        self.text = text
        self.operator = operator  # "+", "-", "*", "/" or None for a symbol

    def _sum(self, other, sign: str, reverse: bool = False):
        other = operand(other)
        if other is None:
            return NotImplemented
        left, right = (other, self) if reverse else (self, other)
        both_sums = left.operator in _SUMS and right.operator in _SUMS
        left_text = f"({left.text})" if both_sums else left.text
        right_text = f"({right.text})" if right.operator in _SUMS else right.text
        return Expr(f"{left_text} {sign} {right_text}", sign)

    def _product(self, other, sign: str, reverse: bool = False):
        other = operand(other)
        if other is None:
            return NotImplemented
        left, right = (other, self) if reverse else (self, other)
        left_text = f"({left.text})" if left.operator in _SUMS else left.text
        right_text = f"({right.text})" if right.operator is not None else right.text
        return Expr(f"{left_text} {sign} {right_text}", sign)

    def __add__(self, other):
        return self._sum(other, "+")

    def __radd__(self, other):
        return self._sum(other, "+", reverse=True)

    def __sub__(self, other):
        return self._sum(other, "-")

    def __rsub__(self, other):
        return self._sum(other, "-", reverse=True)

    def __mul__(self, other):
        return self._product(other, "*")

    def __rmul__(self, other):
        return self._product(other, "*", reverse=True)

    def __truediv__(self, other):
        return self._product(other, "/")

    def __rtruediv__(self, other):
        return self._product(other, "/", reverse=True)

    def __str__(self) -> str:
        return self.text


class Terms:
    """Symbols `{prefix}0 … {prefix}{n-1}` standing for an array's last axis: `terms[..., i]` and `shape`,
    all that `sim.cost.squared_sum` reads of an array."""

    def __init__(self, prefix: str, n: int = 6):
        self.prefix = prefix
        self.shape = (n,)

    def __getitem__(self, index) -> Expr:
        _, i = index  # (..., i)
        return Expr(f"{self.prefix}{i}")
