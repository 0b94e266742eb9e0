"""Template of the per-sample pass `_sample` as a scalar pass and vectorisable ones (steps 1-3 of the loop
of `sim.engines.numpy.run`).

The scalar pass (one lane at a time: libm's atan2, the divergence test, a lane's own branches) takes
each live lane's ψ(k) unwrapped, its divergence test, its measurement (noise, encoder, delay line)
and copies the sample's inputs it needs from its scenario's tracks into workspace rows: JE (joint
errors), PE (pose errors), M (measurement), E (measured errors), TRK (the controller's tracks). The
vector passes then run over all lanes of the block with straight-line code, each its own loop so
that LLVM vectorises it across lanes: the cost sums, the controller's law (one loop per controller
code, chosen once per block), the actuator lag, the clip and the torque's sums. A lane that is not
alive keeps its sums, states and (zero) torque: every write of a vector pass selects the old value
for it, so its results are those of a lane that skipped the sample, bit for bit.

Every lane's operations and their order are those of the one-pass form (`sim.cost`'s terms and the
controllers' laws written out the same way), so its bits are too.
"""

from __future__ import annotations

from ....controllers.base import JOINTS
from ....controllers.registry import REGISTRY
from ....cost import sample_cost, squared_sum
from .control import _per_joint, _Symbols
from .layout import CONTROLLER_CODES, CONTROLLER_TRACKS, JIT, LANES, PARAM_INDEX, TRACKS, Source, Terms, track, w
from .loop import emit_measurement


class _RowSymbols(_Symbols):
    """A law's sample in the vector pass's terms: its tracks read from the TRK rows of the workspace."""

    __slots__ = ()

    def __init__(self, src: Source, definition, form: str):
        super().__init__(src, definition, form)
        for kernel_name, name, rows, first, _ in CONTROLLER_TRACKS[definition.name]:
            base = (first - len(TRACKS)) * JOINTS
            if rows == 1:
                self.track[name] = _per_joint(lambda i, base=base: w("TRK", base + i))
            else:
                self.track[name] = tuple(
                    _per_joint(lambda c, base=base, r=r: w("TRK", base + r * JOINTS + c)) for r in range(rows)
                )


def emit_sample_split(src: Source):
    src(f"@{JIT}")
    src(
        "def _sample(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X, rec_psi,"
        " rec_tau, rec_measured):"
    )
    src.indent()
    src('"""Sample k of the closed loop for each lane (sim.engines.numpy.run, steps 1-3).')
    src("")
    src("A scalar pass (templates/sample.py): from the stage-1 kinematics at X (CPS, SPS, MARGIN, RHO2) the")
    src("true ψ(k) unwrapped against ψ(k-1), the divergence test, the measurement (noise, encoder, delay:")
    src("sim.sensor) and the sample's inputs into rows JE, PE, M, E, TRK; then vector passes over the block:")
    src("the cost sums, the controller, the actuator lag and the clipped torque TAU. A lane that diverges")
    src("records k in KDIV; from then on its state is pinned to the reference with zero torque. Lanes ≥ n")
    src("are padding and record nothing. history: the block's delay line, measurement of slot q, joint i,")
    src("lane j at (q * 6 + i) * LANES + j. Returns (lanes alive, lanes that diverged at this sample).")
    src('"""')
    src("alive = 0")
    src("died = 0")
    src("R = tracks.shape[2]")
    src(f"for j in range({LANES}):")
    src.indent()
    src("s = scenarios[j]")
    src(f"if {w('ALIVE')} == 0.0:")
    src.indent()
    src("_pin(ws, j, s, k, tracks)")
    src("continue")
    src.dedent()
    for i in range(6):
        src(f"prev{i} = {w('PSI', i)}")
        src(f"d{i} = math.atan2({w('SPS', i)}, {w('CPS', i)}) - prev{i} + PI")
        src(f"psi{i} = prev{i} + ((d{i} - TWO_PI * math.floor(d{i} / TWO_PI)) - PI)")
        src(f"je{i} = {track('PSI_REF', i)} - psi{i}")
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
    src("_pin(ws, j, s, k, tracks)")
    src("continue")
    src.dedent()
    src("alive += 1")
    for i in range(6):
        src(f"{w('JE', i)} = je{i}")
        src(f"{w('PE', i)} = {track('X_REF', i)} - {w('X', i)}")
        src(f"{w('PSI', i)} = psi{i}")
    emit_measurement(src)
    for i in range(6):
        src(f"{w('M', i)} = m{i}")
        src(f"{w('E', i)} = e{i}")
    src(f"for r in range({len(TRACKS)}, R):")
    src.indent()
    src("for c in range(6):")
    src.indent()
    src(f"ws[(W_TRK + (r - {len(TRACKS)}) * 6 + c) * LANES + j] = tracks[s, k, r, c]")
    src.dedent()
    src.dedent()
    src.dedent()
    src("if alive == 0:")
    src.indent()
    src("return alive, died")
    src.dedent()
    emit_sums(src)
    emit_control_vector(src)
    emit_torque(src)
    src("if record:")
    src.indent()
    src(f"for j in range({LANES}):")
    src.indent()
    src(f"if {w('ALIVE')} != 0.0 and start + j < n:")
    src.indent()
    for i in range(6):
        src(f"rec_X[k, start + j, {i}] = {w('X', i)}")
        src(f"rec_psi[k, start + j, {i}] = {w('PSI', i)}")
        src(f"rec_tau[k, start + j, {i}] = {w('TAU', i)}")
        src(f"rec_measured[k, start + j, {i}] = {w('M', i)}")
    src.dedent()
    src.dedent()
    src.dedent()
    src("return alive, died")
    src.dedent()
    src()
    src()


def emit_sums(src: Source):
    src("# Eq. 12 and the e_MS sum of the live lanes: squared_sum(joint) + squared_sum(pose), each left to right")
    src(f"for j in range({LANES}):")
    src.indent()
    src(f"live = {w('ALIVE')} != 0.0")
    for i in range(6):
        src(f"je{i} = {w('JE', i)}")
        src(f"pe{i} = {w('PE', i)}")
    src(f"cost = {w('COST')} + ({sample_cost(Terms('je'), Terms('pe'))})")
    for i in range(6):
        src(f"jd{i} = je{i} * RAD_TO_DEG")
    src(f"jsq = {w('JSQ')} + ({squared_sum(Terms('jd'))})")
    src(f"{w('COST')} = cost if live else {w('COST')}")
    src(f"{w('JSQ')} = jsq if live else {w('JSQ')}")
    src.dedent()


def emit_control_vector(src: Source):
    """One lane loop per controller code, chosen once per block: each code's law from E to the command
    rows CMD and its new states (kept for a lane that is not alive)."""
    for index, (code, name, form) in enumerate(CONTROLLER_CODES):
        definition = REGISTRY[name]
        src(f"{'if' if index == 0 else 'elif'} controller == {code}:")
        src.indent()
        src(f"for j in range({LANES}):")
        src.indent()
        src(f"live = {w('ALIVE')} != 0.0")
        for i in range(JOINTS):
            src(f"e{i} = {w('E', i)}")
        for r, state in enumerate(definition.states):
            for i in range(JOINTS):
                src(f"state_{state}{i} = {w(f'C{r}', i)}")
        command, new_state = definition.law(_RowSymbols(src, definition, form))
        for i in range(JOINTS):
            src(f"{w('CMD', i)} = {command[i]}")
        if set(new_state) != set(definition.states):
            raise AssertionError(f"{name}'s law returned the states {sorted(new_state)}")
        for r, state in enumerate(definition.states):
            for i in range(JOINTS):
                src(f"new_{state}{i} = {new_state[state][i]}")
        for r, state in enumerate(definition.states):
            for i in range(JOINTS):
                src(f"{w(f'C{r}', i)} = new_{state}{i} if live else state_{state}{i}")
        src.dedent()
        src.dedent()


def emit_torque(src: Source):
    """The lag, the clip, the torque's sums and the saturation count of the live lanes."""
    src(f"for j in range({LANES}):")
    src.indent()
    src(f"live = {w('ALIVE')} != 0.0")
    src(f"tau_max = {w('P', PARAM_INDEX['tau_max'])}")
    for i in range(6):
        src(f"command{i} = {w('CMD', i)}")
    emit_lag_vector(src)
    for i in range(6):
        src(f"tau{i} = _clip(command{i}, tau_max)")
        src(f"{w('TAU', i)} = tau{i} if live else {w('TAU', i)}")
        src(f"{w('PEAK', i)} = _nan_max({w('PEAK', i)}, abs(tau{i})) if live else {w('PEAK', i)}")
        src(f"{w('TSQ', i)} = {w('TSQ', i)} + tau{i} * tau{i} if live else {w('TSQ', i)}")
    # sim.cost.sample_saturated: at least one joint's command beyond the limit
    src("saturated = " + " or ".join(f"abs(command{i}) > tau_max" for i in range(6)))
    src(f"{w('SAT')} = {w('SAT')} + 1.0 if live and saturated else {w('SAT')}")
    src.dedent()


def emit_lag_vector(src: Source):
    """The actuator lag (sim.engines.numpy): y(0) = u(0), y(k) = a y(k-1) + (1 - a) u(k), for the lanes with one."""
    src(f"lag = {w('P', PARAM_INDEX['lag'])}")
    src("lag_on = lag != 0.0")
    for i in range(6):
        src(f"command{i} = lag * {w('LAG', i)} + (1.0 - lag) * command{i} if lag_on and k != 0 else command{i}")
        src(f"{w('LAG', i)} = command{i} if lag_on and live else {w('LAG', i)}")
