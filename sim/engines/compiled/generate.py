"""Write `sim/engines/compiled/_kernel.py`, the numba kernel of the compiled engine.

Run `python -m sim.engines.compiled.generate` after changing this file or the templates it
writes from (`templates/`; `--check` only compares). The kernel is generated rather than written
by hand because its speed comes from straight-line code: the six legs, the 6×6 mass matrix (lower
triangle) and its Cholesky solve are unrolled into one loop body over the lanes of a block, which
LLVM vectorises across lanes. Writing that by hand would be a thousand lines of index
bookkeeping; here every leg is one template.

Layout of the generated kernel (see the module docstring it writes):
- a lane is one individual on one scenario, a block `LANES` lanes of any scenarios; its whole state
  lives in one flat float64 workspace `ws` of `WS_SIZE` values, quantity q of lane j at
  `ws[q * LANES + j]`. All offsets are literals, so LLVM proves the loads and stores of a pass
  independent and vectorises without runtime alias checks. A lane's scenario parameters are rows
  of the workspace too; its per-sample inputs are its scenario's tracks (`templates.layout`);
- per RK4 stage four passes run over the lanes: `_trig` (sin/cos of roll, pitch, yaw: libm calls,
  kept out of the vectorised loops), `_prepare` (leg kinematics, mass matrix, its Cholesky factor
  and the bias: everything that does not depend on the torque), `_finish` (add the torque, solve,
  Euler-angle accelerations) and `_rk` (the RK4 bookkeeping);
- a block with Coulomb friction runs `_coulomb` (tanh, a libm call) after each `_prepare`;
- once per sample `_sample` (scalar per lane: atan2 for ψ, the divergence test, cost sums, the
  encoder and delay, the controller and the actuator lag) computes the torque held over the next step.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .templates.layout import (
    CONTROLLER_CODES,
    CONTROLLER_TRACKS,
    INLINE_JIT,
    JIT,
    LANES,
    N_GAINS,
    N_STATES,
    N_TRACKS,
    NARROW_LANES,
    OFFSETS,
    PARAMETERS,
    ROWS,
    SLOTS,
    TRACKS,
    Source,
    block_width,
)
from .templates.legs import emit_coulomb, emit_prepare, emit_trig
from .templates.loop import HELPERS, emit_block, emit_entry, emit_pin, emit_sample
from .templates.solve import emit_finish, emit_rk

KERNEL_PATH = Path(__file__).with_name("_kernel.py")


def render() -> str:
    """The text of `_kernel.py`."""
    src = Source()
    src("# GENERATED FILE - do not edit. Written by sim/engines/compiled/generate.py; rerun")
    src("# `python -m sim.engines.compiled.generate` after changing the generator (a test checks they agree).")
    src('"""The numba kernel of the compiled engine (generated; see sim/engines/compiled/generate.py).')
    src("")
    src(f"Blocks of LANES = {LANES} lanes, a lane one individual on one scenario; a block's state is one flat")
    src("float64 workspace, quantity q of lane j at ws[q * LANES + j] (offsets W_*), the lane's scenario")
    src("parameters included. Each pass is one loop over the lanes with straight-line code, vectorised")
    src("across lanes; no value ever crosses lanes. Every pass is written out again for narrow blocks of")
    src(f"NARROW_LANES = {NARROW_LANES} lanes (the functions named _4), the same operations on each lane.")
    src('"""')
    src()
    src("import math")
    src()
    src("import numpy as np")
    src("from numba import njit, prange")
    src()
    src(f"LANES = {LANES}")
    src(f"NARROW_LANES = {NARROW_LANES}")
    src("PI = math.pi")
    src("TWO_PI = 2.0 * math.pi")
    src("RAD_TO_DEG = 180.0 / math.pi")
    src()
    src("# controller codes, one per controller and form (sim.controllers.registry)")
    for code, (name, controller, form) in enumerate(CONTROLLER_CODES):
        src(f"{name} = {code}  # {controller}" + (f", {form}" if form else ""))
    src('# (controller, form or "") of each code, in code order')
    src(
        "CONTROLLER_KEYS = ("
        + " ".join(f'("{controller}", "{form}"),' for _, controller, form in CONTROLLER_CODES)
        + ")"
    )
    src(f"N_GAINS = {N_GAINS}  # gain rows of a lane: the most gains of any controller")
    src(f"N_STATES = {N_STATES}  # state rows of a lane: the most states of any controller")
    src()
    src("# robot parameter vector p: index, name")
    src("PARAMETERS = (")
    for name, meaning in PARAMETERS:
        src(f'    "{name}",  # {meaning}')
    src(")")
    src(f"N_PARAMETERS = {len(PARAMETERS)}")
    src("# the index of each parameter in p (and in the rows W_P of the workspace)")
    for index, (name, _) in enumerate(PARAMETERS):
        src(f"P_{name.upper()} = {index}")
    src()
    src("# per-sample inputs of a scenario, tracks[s, k, TRACK + row, :]: first row, meaning")
    for index, (name, _, meaning) in enumerate(TRACKS):
        src(f"{name} = {index}  # {meaning}")
    src("# each controller's own tracks, after those (one controller runs per call: their rows overlap)")
    for tracks in CONTROLLER_TRACKS.values():
        for name, _, rows, first, meaning in tracks:
            src(f"{name} = {first}  # {rows} row{'s' if rows > 1 else ''}: {meaning}")
    src("# the `Prepared` field each scenario track is read from, in order")
    src("TRACKS = (" + " ".join(f'"{field}",' for _, field, _ in TRACKS) + ")")
    src("# per controller, each of its tracks: its name in `Prepared.tracks`, first row, rows")
    src("CONTROLLER_TRACKS = {")
    for controller, tracks in CONTROLLER_TRACKS.items():
        entries = " ".join(f'("{field}", {first}, {rows}),' for _, field, rows, first, _ in tracks)
        src(f'    "{controller}": ({entries}),')
    src("}")
    src(f"N_TRACKS = {N_TRACKS}  # the most track rows of any controller's call")
    src()
    src("# workspace rows (each LANES values): first row of each quantity")
    for name, rows, meaning in SLOTS:
        src(f"W_{name} = {OFFSETS[name]}  # {rows} rows: {meaning}")
    src(f"WS_ROWS = {ROWS}")
    src("WS_SIZE = WS_ROWS * LANES")
    src(HELPERS.format(jit=JIT, inline_jit=INLINE_JIT))
    src()
    for width in (LANES, NARROW_LANES):  # the passes of full blocks, then of narrow ones
        with block_width(width):
            emit_pin(src)
            emit_trig(src)
            emit_prepare(src)
            emit_coulomb(src)
            emit_finish(src)
            emit_rk(src)
            emit_sample(src)
            emit_block(src)
    emit_entry(src)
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
            print(f"{KERNEL_PATH} is out of date: run python -m sim.engines.compiled.generate", file=sys.stderr)
            return 1
        return 0
    if current != text:
        KERNEL_PATH.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
