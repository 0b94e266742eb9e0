"""Whether the compiled kernel's lanes run in SIMD, and where its time goes. Asserts nothing.

1. The instructions of each pass, from a fresh (uncached, so inspectable) compile of its Python
   function for the types the kernel calls it with (`Dispatcher.inspect_asm`): floating-point
   arithmetic on packed doubles in 256-bit (ymm) and 128-bit (xmm) registers, on scalar doubles
   (`sd`), the FMAs among them, and the libm functions it calls. Beside them the flops one lane runs
   in the pass, counted from the source (`benchmarks/kernel_flops.py`): where the lane loop is
   vectorised 4 wide, each source flop is about one packed instruction per 4 lanes (fewer where
   LLVM merged equal products).
2. The time of each pass on one block of lanes at a realistic state (the default scenario's
   reference at sample `SAMPLE`, stable gains), on one thread: each pass called `CALLS` times in a
   compiled loop (an input it reads nudged by 1e-12 each round, so that no call can be hoisted), per lane
   and call, and per individual-step with the calls a step makes; the rest of the kernel's time per
   individual-step (the sample pass, `_block`'s loop) is the kernel's measured time minus those.

Run: `python benchmarks/kernel_simd.py` from the repository root (about a minute: the fresh
compiles).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import kernel_flops  # noqa: E402
from plant import STABLE  # noqa: E402

import sim  # noqa: E402
from sim.controllers.registry import controller as controller_declaration  # noqa: E402
from sim.engines import compiled  # noqa: E402
from sim.engines.compiled import _kernel  # noqa: E402
from sim.scenario import check_gains  # noqa: E402

SAMPLE = 500
CALLS = 100_000
_ARITHMETIC = r"v?(?:add|sub|mul|div|sqrt|fn?m(?:add|sub)\d{3})"
_LIBM = ("sincos", "sin", "cos", "atan2", "tanh", "floor")


def census(asm: str) -> dict[str, int]:
    """Counts of a function's floating-point instructions in its assembly (AT&T syntax)."""
    lines = [line.split("#")[0] for line in asm.splitlines()]
    packed = [line for line in lines if re.search(rf"\b{_ARITHMETIC}pd\b", line)]
    out = {
        "packed ymm": sum("%ymm" in line for line in packed),
        "packed xmm": sum("%ymm" not in line for line in packed),
        "scalar sd": sum(bool(re.search(rf"\b{_ARITHMETIC}sd\b", line)) for line in lines),
        "fma": sum(bool(re.search(r"\bvfn?m(?:add|sub)\d{3}[ps]d\b", line)) for line in lines),
        "round": sum(bool(re.search(r"\bv?round[ps]d\b", line)) for line in lines),
    }
    for name in _LIBM:
        out[name] = len(re.findall(rf"[$\s]{name}(?:@PLT)?\b", asm))
    return out


def block_arguments():
    """One block's arguments of each pass: (ws, the `_sample` arguments after ws, dt), the workspace
    at the default scenario's reference state of sample SAMPLE with stable gains in every lane."""
    scenario = sim.Scenario(controller="model_based", trajectory="spiral", engine="compiled")
    prepared = scenario.prepared
    lanes = _kernel.LANES
    ws = np.zeros(_kernel.WS_SIZE)
    block = ws.reshape(_kernel.WS_ROWS, lanes)
    block[_kernel.W_P : _kernel.W_P + _kernel.N_PARAMETERS] = compiled.scenario_parameters(prepared)[:, None]
    for slot, field in (("X", "X_ref"), ("XS", "X_ref"), ("V", "Xd_ref"), ("VS", "Xd_ref"), ("PSI", "psi_ref")):
        offset = getattr(_kernel, f"W_{slot}")
        block[offset : offset + 6] = getattr(prepared, field)[SAMPLE][:, None]
    gains = check_gains("model_based", {name: np.full((1, 6), value) for name, value in STABLE.items()})
    for row, name in enumerate(controller_declaration("model_based").gain_names):
        block[_kernel.W_G0 + 6 * row : _kernel.W_G0 + 6 * row + 6] = gains[name][0][:, None]
    block[_kernel.W_ALIVE] = 1.0
    _kernel._trig(ws)  # the stage outputs the later passes read: TRIG, the kinematics, ACC
    _kernel._prepare(ws)
    _kernel._finish(ws)
    tracks = compiled._tracks([prepared], "model_based")
    empty = np.empty((1, 1, 6))
    sample_arguments = (
        SAMPLE,
        0,
        lanes,
        np.zeros(lanes, dtype=np.int64),
        compiled._CODES[("model_based", "")],
        float(prepared.sample_time),
        compiled._FUZZY_TABLE,
        tracks,
        np.zeros(6 * lanes),
        False,
        empty,
        empty,
        empty,
        empty,
    )
    return ws, sample_arguments, float(prepared.sample_time)


def print_census(ws, sample_arguments, dt) -> None:
    per_pass, _ = kernel_flops.per_step(kernel_flops.KERNEL.read_text())
    sources = {name: kernel_flops.flops(counts) for (name, stage), counts in per_pass.items() if stage in (None, 2)}
    signatures = {
        "_trig": (ws,),
        "_prepare": (ws,),
        "_coulomb": (ws,),
        "_finish": (ws,),
        "_rk": (ws, 2, dt),
        "_sample": (ws, *sample_arguments),
    }
    print("instructions of each pass (fresh compile; a packed ymm instruction works on 4 lanes):")
    columns = ("packed ymm", "packed xmm", "scalar sd", "fma", "round", *_LIBM)
    print("{:<9} {:>12}".format("pass", "source flops") + "".join(f" {c:>10}" for c in columns))
    for name, arguments in signatures.items():
        fresh = numba.njit(error_model="numpy")(getattr(_kernel, name).py_func)
        fresh.compile(tuple(numba.typeof(a) for a in arguments))
        counts = census(fresh.inspect_asm(fresh.signatures[0]))
        flops = sources.get(name, kernel_flops.flops(kernel_flops.count_pass(kernel_flops.KERNEL.read_text(), name)))
        print(f"{name:<9} {flops:>12}" + "".join(f" {counts[c]:>10}" for c in columns))
    print("(_rk: its stage 2-3 branch's flops; its assembly holds all four stages)")
    print()


def _repeat(function, nudge: int):
    @numba.njit(error_model="numpy")
    def repeat(ws, calls):
        for _ in range(calls):
            ws[nudge] += 1e-12
            function(ws)

    return repeat


def _repeat_rk(function, nudge: int):
    @numba.njit(error_model="numpy")
    def repeat(ws, calls, dt):
        for call in range(calls):
            ws[nudge] += 1e-12
            function(ws, 1 + call % 4, dt)

    return repeat


def pass_times(ws, dt) -> dict[str, tuple[float, float]]:
    """{pass: (wall, CPU) [s] per lane and call}, one thread, best of three."""
    lanes = _kernel.LANES  # each pass's nudge: an input of lane 0 it reads
    runners = {
        "_trig": (_repeat(_kernel._trig, (_kernel.W_XS + 3) * lanes), ()),  # roll
        "_prepare": (_repeat(_kernel._prepare, _kernel.W_XS * lanes), ()),  # x
        "_finish": (_repeat(_kernel._finish, _kernel.W_TAU * lanes), ()),
        "_rk": (_repeat_rk(_kernel._rk, _kernel.W_ACC * lanes), (dt,)),
    }
    out = {}
    for name, (runner, extra) in runners.items():
        start = ws.copy()
        runner(start.copy(), 10, *extra)  # compile
        best = (np.inf, np.inf)
        for _ in range(3):
            trial = start.copy()
            wall, cpu = time.perf_counter(), time.process_time()
            runner(trial, CALLS, *extra)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            best = min(best, (wall, cpu))
        out[name] = (best[0] / (CALLS * _kernel.LANES), best[1] / (CALLS * _kernel.LANES))
    return out


def kernel_step_time(lanes: int = 96) -> tuple[float, float]:
    """(wall, CPU) [s] per individual-step of the whole kernel on one thread, stable gains, best of three."""
    scenario = sim.Scenario(controller="model_based", trajectory="spiral", engine="compiled")
    K = scenario.prepared.t.shape[0]
    gains = check_gains("model_based", {name: np.full((lanes, 6), value) for name, value in STABLE.items()})
    numba.set_num_threads(1)
    best = (np.inf, np.inf)
    for _ in range(3):
        wall, cpu = time.perf_counter(), time.process_time()
        compiled.run_lanes([scenario.prepared], "model_based", gains, np.zeros(lanes, dtype=np.int64))
        best = min(best, (time.perf_counter() - wall, time.process_time() - cpu))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return best[0] / (lanes * K), best[1] / (lanes * K)


def print_times(ws, dt) -> None:
    compiled.warm_up()
    times = pass_times(ws, dt)
    step_wall, step_cpu = kernel_step_time()
    calls = {"_trig": 4, "_prepare": 4, "_finish": 4, "_rk": 4}
    print("time of each pass per lane (1 thread), and its share of an individual-step:")
    print(
        "{:<22} {:>14} {:>10} {:>13} {:>14} {:>8}".format(
            "pass", "ns/lane/call", "CPU", "calls/step", "ns/step", "share"
        )
    )
    accounted = 0.0
    for name, (wall, cpu) in times.items():
        per_step = wall * calls[name]
        accounted += per_step
        print(
            f"{name:<22} {wall * 1e9:>14.1f} {cpu * 1e9:>10.1f} {calls[name]:>13} {per_step * 1e9:>14.1f}"
            f" {per_step / step_wall:>8.1%}"
        )
    rest = step_wall - accounted
    print(f"{'the rest (_sample, …)':<22} {'':>14} {'':>10} {'':>13} {rest * 1e9:>14.1f} {rest / step_wall:>8.1%}")
    print(
        f"{'the kernel':<22} {'':>14} {'':>10} {'':>13} {step_wall * 1e9:>14.1f} {1:>8.0%}"
        f"   (CPU {step_cpu * 1e9:.1f} ns/step: {1 / step_wall:,.0f} individual-steps/s on one thread)"
    )


def main() -> None:
    ws, sample_arguments, dt = block_arguments()
    print_census(ws, sample_arguments, dt)
    print_times(ws, dt)


if __name__ == "__main__":
    main()
