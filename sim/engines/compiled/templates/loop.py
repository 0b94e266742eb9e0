"""Templates of the per-sample pass and the loops: `_sample` (ψ, divergence, cost, controllers), the
scalar helpers, `_block` (one block of lanes over all samples) and `run_blocks` (the entry point).

`_sample` is step 1-3 of the loop of `sim.engines.numpy.run`: the Eq. 12 and e_MS terms are
written out from `sim.cost.sample_cost` and `sim.cost.squared_sum` called on symbols; the
controllers are `sim.controllers`' laws written out the same way (`control`), one branch per
controller code; the clipping test counted for the saturation is `sim.cost.sample_saturated`,
joint by joint.

Every lane reads its scenario's inputs: its parameters from its rows P of the workspace and its
tracks at `tracks[s, k, TRACK, :]`, s = `scenarios[j]`; so a block may mix scenarios.
"""

from __future__ import annotations

from ....cost import sample_cost, squared_sum
from .control import emit_control
from .layout import JIT, LANES, N_GAINS, N_STATES, NARROW_LANES, PARAM_INDEX, Source, Terms, lanes, named, track, w


def emit_sample(src: Source):
    src(f"@{JIT}")
    src(
        f"def {named('_sample')}(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X,"
        " rec_psi, rec_tau, rec_measured):"
    )
    src.indent()
    src('"""Sample k of the closed loop for each lane (sim.engines.numpy.run, steps 1-3).')
    src("")
    src("From the stage-1 kinematics at X (CPS, SPS, MARGIN, RHO2): the true ψ(k) unwrapped against")
    src("ψ(k-1), the divergence test, the cost sums, the measurement (noise, encoder, delay: sim.sensor),")
    src("the controller, the actuator lag and the clipped torque TAU. A lane")
    src("that diverges records k in KDIV; from then on its state is pinned to the reference with zero")
    src(f"torque so that it computes only finite, harmless numbers. Lanes start..start+{lanes() - 1} are")
    src("lanes start… of the batch, of scenarios `scenarios`; those ≥ n are padding and record nothing.")
    src(f"history: the block's delay line, measurement of slot q, joint i, lane j at (q * 6 + i) * {lanes()} + j.")
    src("Returns (lanes alive, lanes that diverged at this sample).")
    src('"""')
    src("alive = 0")
    src("died = 0")
    src(f"for j in range({lanes()}):")
    src.indent()
    src("s = scenarios[j]")
    src(f"if {w('ALIVE')} == 0.0:")
    src.indent()
    src(f"{named('_pin')}(ws, j, s, k, tracks)")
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
    src(f"{named('_pin')}(ws, j, s, k, tracks)")
    src("continue")
    src.dedent()
    src("alive += 1")
    src("# Eq. 12 and the e_MS sum: squared_sum(joint) + squared_sum(pose), each left to right")
    for a in range(6):
        src(f"pe{a} = {track('X_REF', a)} - {w('X', a)}")
    # sim.cost.sample_cost itself, called on the symbols: one definition of Eq. 12 for both engines
    src(f"{w('COST')} = {w('COST')} + ({sample_cost(Terms('je'), Terms('pe'))})")
    for i in range(6):
        src(f"jd{i} = je{i} * RAD_TO_DEG")
    # sim.cost.sample_joint_sq_deg, once the errors are in degrees (RAD_TO_DEG is sim.cost's)
    src(f"{w('JSQ')} = {w('JSQ')} + ({squared_sum(Terms('jd'))})")
    emit_measurement(src)
    emit_control(src)
    src(f"tau_max = {w('P', PARAM_INDEX['tau_max'])}")
    emit_lag(src)
    for i in range(6):
        src(f"tau{i} = _clip(command{i}, tau_max)")
        src(f"{w('TAU', i)} = tau{i}")
        src(f"{w('PEAK', i)} = _nan_max({w('PEAK', i)}, abs(tau{i}))")
        src(f"{w('TSQ', i)} = {w('TSQ', i)} + tau{i} * tau{i}")
        src(f"{w('PSI', i)} = psi{i}")
    # sim.cost.sample_saturated: at least one joint's command beyond the limit
    src("if " + " or ".join(f"abs(command{i}) > tau_max" for i in range(6)) + ":")
    src.indent()
    src(f"{w('SAT')} = {w('SAT')} + 1.0")
    src.dedent()
    src("if record and start + j < n:")
    src.indent()
    for i in range(6):
        src(f"rec_X[k, start + j, {i}] = {w('X', i)}")
        src(f"rec_psi[k, start + j, {i}] = psi{i}")
        src(f"rec_tau[k, start + j, {i}] = tau{i}")
        src(f"rec_measured[k, start + j, {i}] = m{i}")
    src.dedent()
    src.dedent()
    src("return alive, died")
    src.dedent()
    src()
    src()


def emit_measurement(src: Source):
    """m = q(ψ + noise) (sim.sensor.quantise), through the delay line, and the errors e = ψ_ref - m."""
    src("# the encoder: noise, then the nearest level (sim.sensor.quantise), then the delay line")
    for i in range(6):
        src(f"m{i} = psi{i} + {track('NOISE', i)}")
    src(f"resolution = {w('P', PARAM_INDEX['encoder_resolution'])}")
    src("if resolution != 0.0:")
    src.indent()
    for i in range(6):
        src(f"m{i} = math.floor(m{i} / resolution + 0.5) * resolution")
    src.dedent()
    src(f"delay = int({w('P', PARAM_INDEX['delay_samples'])})")
    src("if delay != 0:")
    src.indent()
    src(f"slot = (k % (delay + 1)) * 6 * {lanes()} + j")
    src(f"back = (max(k - delay, 0) % (delay + 1)) * 6 * {lanes()} + j")
    for i in range(6):
        src(f"history[slot + {i * lanes()}] = m{i}")
    for i in range(6):
        src(f"m{i} = history[back + {i * lanes()}]")
    src.dedent()
    for i in range(6):
        src(f"e{i} = {track('PSI_REF', i)} - m{i}")


def emit_pin(src: Source):
    src(f"""@{JIT}
def {named("_pin")}(ws, j, s, k, tracks):
    \"\"\"Hold a diverged lane j (of scenario s) at the reference state of sample k with zero torque: its
    numbers stay finite (no NaN, inf or subnormal slows the block down) and are never reported.\"\"\"
    for a in range(6):
        ws[(W_X + a) * {lanes()} + j] = tracks[s, k, X_REF, a]
        ws[(W_XS + a) * {lanes()} + j] = tracks[s, k, X_REF, a]
        ws[(W_V + a) * {lanes()} + j] = tracks[s, k, XD_REF, a]
        ws[(W_VS + a) * {lanes()} + j] = tracks[s, k, XD_REF, a]
        ws[(W_TAU + a) * {lanes()} + j] = 0.0
""")
    src()


def emit_lag(src: Source):
    """The actuator lag on the command (sim.engines.numpy): y(0) = u(0), y(k) = a y(k-1) + (1 - a) u(k)."""
    src(f"lag = {w('P', PARAM_INDEX['lag'])}")
    src("if lag != 0.0:")
    src.indent()
    for i in range(6):
        src("if k != 0:")
        src.indent()
        src(f"command{i} = lag * {w('LAG', i)} + (1.0 - lag) * command{i}")
        src.dedent()
        src(f"{w('LAG', i)} = command{i}")
    src.dedent()


HELPERS = '''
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


# inlined by numba, not left to LLVM: whether LLVM inlines the FIC's six calls a sample into `_sample`
# hangs on the size of the other controllers' branches, and once cost the FIC a tenth of its speed
@{inline_jit}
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


def emit_block(src: Source):
    # a lane's controller state starts at 0 and its gains are rows of `gains`, as many as the registry needs
    width = lanes()
    states = "".join(f"            ws[(W_C{r} + a) * {width} + j] = 0.0\n" for r in range(N_STATES))
    gains = "".join(f"            ws[(W_G{r} + a) * {width} + j] = gains[{r}, g, a]\n" for r in range(N_GAINS))
    trig, prepare, sample, coulomb, finish, rk = (
        named(f) for f in ("_trig", "_prepare", "_sample", "_coulomb", "_finish", "_rk")
    )
    src(f'''@{JIT}
def {named("_block")}(ws, scenarios, history, start, n, lane_scenario, p, table, controller, dt, gains, tracks, record,
           rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq,
           saturated):
    """The closed loop of lanes start…min(start + {width}, n) - 1 over all K samples, a block of {width} lanes.

    The lanes past n are padding: copies of lane n - 1, computed and discarded, so that every
    pass runs over full blocks and a lane's bits never depend on its neighbours. scenarios: ({width},)
    filled here with the block's lane -> scenario map; history: the block's delay line. The Coulomb
    pass runs only in a block with a lane that has Coulomb friction.
    """
    K = tracks.shape[1]
    friction = False
    for j in range({width}):
        g = min(start + j, n - 1)
        s = lane_scenario[g]
        scenarios[j] = s
        for q in range(N_PARAMETERS):
            ws[(W_P + q) * {width} + j] = p[s, q]
        if p[s, P_COULOMB] != 0.0:
            friction = True
        for a in range(6):
            ws[(W_X + a) * {width} + j] = tracks[s, 0, X_REF, a]
            ws[(W_V + a) * {width} + j] = tracks[s, 0, XD_REF, a]
            ws[(W_XS + a) * {width} + j] = tracks[s, 0, X_REF, a]
            ws[(W_VS + a) * {width} + j] = tracks[s, 0, XD_REF, a]
            ws[(W_PSI + a) * {width} + j] = tracks[s, 0, PSI_REF, a]
            ws[(W_TAU + a) * {width} + j] = 0.0
            ws[(W_LAG + a) * {width} + j] = 0.0
{states}            ws[(W_PEAK + a) * {width} + j] = 0.0
            ws[(W_TSQ + a) * {width} + j] = 0.0
{gains}        ws[W_COST * {width} + j] = 0.0
        ws[W_JSQ * {width} + j] = 0.0
        ws[W_ALIVE * {width} + j] = 1.0
        ws[W_KDIV * {width} + j] = K
        ws[W_SAT * {width} + j] = 0.0
    for k in range(K):
        {trig}(ws)
        {prepare}(ws)
        alive, died = {sample}(ws, k, start, n, scenarios, controller, dt, table, tracks, history, record, rec_X,
                              rec_psi, rec_tau, rec_measured)
        if alive == 0 or k + 1 == K:
            break
        if died:
            # the lanes just pinned to the reference need their stage-1 kinematics anew
            {trig}(ws)
            {prepare}(ws)
        if friction:
            {coulomb}(ws)
        {finish}(ws)
        {rk}(ws, 1, dt)
        for stage in range(2, 5):
            {trig}(ws)
            {prepare}(ws)
            if friction:
                {coulomb}(ws)
            {finish}(ws)
            {rk}(ws, stage, dt)
    for j in range(min({width}, n - start)):
        g = start + j
        cost_sum[g] = ws[W_COST * {width} + j]
        joint_sq_deg[g] = ws[W_JSQ * {width} + j]
        diverged_at[g] = int(ws[W_KDIV * {width} + j])
        saturated[g] = int(ws[W_SAT * {width} + j])
        for a in range(6):
            torque_peak[g, a] = ws[(W_PEAK + a) * {width} + j]
            torque_sq[g, a] = ws[(W_TSQ + a) * {width} + j]
''')
    src()


def emit_entry(src: Source):
    src(f'''# nogil: a worker renews its lease from another thread while a generation runs
@njit(parallel=True, nogil=True, cache=True, error_model="numpy")
def run_blocks(lane_scenario, p, table, controller, dt, gains, tracks, record, rec_X, rec_psi, rec_tau, rec_measured,
               cost_sum, joint_sq_deg, diverged_at, torque_peak, torque_sq, saturated, blocks, first):
    """The closed loops of L lanes, each an individual on a scenario, in blocks of {LANES} or {NARROW_LANES} lanes, one
    thread's blocks after each other and the threads in parallel.

    lane_scenario: (L,) int64, the scenario s of each lane; p: (S, N_PARAMETERS) the scenarios'
    parameters (PARAMETERS); table: (49,) fuzzy rule outputs; controller: one of the controller
    codes; dt: sample time [s]; gains: (N_GAINS, L, 6) each lane's gains in the controller's canonical
    order (unused rows 0); tracks: (S, K, R, 6) the scenarios' per-sample inputs (TRACKS, then the
    controller's rows of CONTROLLER_TRACKS);
    record: whether to fill rec_X, rec_psi, rec_tau, rec_measured (K, L, 6) (NaN-filled by the caller)
    or ignore them; blocks: (B, 2) int64, each block's first lane and width ({LANES} or {NARROW_LANES}), thread t's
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
            if width == {LANES}:
                _block(ws, scenarios, history, start, end, lane_scenario, p, table, controller, dt, gains, tracks,
                       record, rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg, diverged_at,
                       torque_peak, torque_sq, saturated)
            else:
                _block_{NARROW_LANES}(ws, scenarios, history, start, end, lane_scenario, p, table, controller, dt,
                         gains, tracks, record, rec_X, rec_psi, rec_tau, rec_measured, cost_sum, joint_sq_deg,
                         diverged_at, torque_peak, torque_sq, saturated)
''')
