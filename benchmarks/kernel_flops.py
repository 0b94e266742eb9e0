"""The compiled kernel's floating-point operations per individual-step, counted from the generated
source, its measured rate, and the fraction of the machine's peak it reaches. Asserts nothing.

The count: `sim/engines/compiled/_kernel.py` parsed (Python's `ast`), each pass's lane loop
(`for j in range(LANES)`) walked as one live lane runs it on the chosen configuration (controller,
and which of Coulomb friction, encoder, delay, actuator lag are on): its `+ - * /` on floats and
its `math.sqrt` are flops (index arithmetic inside subscripts and integer counters are not);
negations, comparisons and libm calls (sin and cos as sincos, atan2, floor, tanh) are listed
beside them, not counted. The branches are taken as a live, unsaturated lane after its first
sample takes them (`BRANCHES`; a branch the rules do not know stops the count). The passes an
individual-step runs are read from `_block`'s loop over the samples: a sample pass and four RK4
stages (`_trig`, `_prepare`, `_coulomb` with friction, `_finish`, `_rk`). The compiled code may
execute fewer: LLVM merges equal products (J·Q and Q·J); `benchmarks/kernel_simd.py` shows the
packed instructions beside these counts.

The rate: the default scenario (model_based, the 2 s spiral at 1 kHz) with stable gains, N = 100
lanes on one scenario and 8 × 100 lanes on the eight scenarios of `benchmarks/plant.py`, one
kernel call each (`sim.engines.compiled.run_lanes`), on 1 and 2 threads, `ROUNDS` alternated
rounds, the best wall and the best CPU time kept. The fraction of peak is of flops per CPU-second
(what a core does while the kernel runs on it, whatever else shares the machine) against one core's
peak, nominal and measured (`benchmarks/kernel_peak.py`).

Run: `python benchmarks/kernel_flops.py` from the repository root (`--count-only`: the count alone).
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import sys
import time
from collections import Counter
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KERNEL = ROOT / "sim" / "engines" / "compiled" / "_kernel.py"
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import kernel_peak  # noqa: E402
from plant import STABLE, robust_scenarios  # noqa: E402

import sim  # noqa: E402
from sim.engines import compiled  # noqa: E402
from sim.scenario import check_gains  # noqa: E402

FLOPS = ("add", "sub", "mul", "div", "sqrt")
"""The operations counted as flops, one each."""
_BINARY = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.Div: "div"}
_LIBM = {"sin", "cos", "atan2", "tanh", "exp", "log"}
"""libm calls (sin and cos of one angle become one sincos); math.floor is a rounding instruction."""
_FREE = {"abs", "min", "max", "int", "float", "isfinite", "_clip", "_nan_max", "range"}
"""Calls that are comparisons, sign masks or conversions: no flop."""
_INTEGER_NAMES = {"j", "k", "s", "i", "jj", "g", "delay", "slot", "back", "alive", "died", "stage", "start", "n"}


class Config(NamedTuple):
    """A lane's configuration: its controller code's name in the kernel (`MODEL_BASED`, `PID`, …) and
    which effects are on."""

    controller: str = "MODEL_BASED"
    friction: bool = False
    encoder: bool = False
    delay: bool = False
    lag: bool = False


DEFAULT = Config()
"""The default job's lanes: model_based, no friction, encoder, delay or lag."""

# (pattern of a branch's test, as ast.unparse writes it) -> whether a live lane of `config` in the
# steady state (sample k > 0, alive, not saturated, nothing recorded) takes it
BRANCHES = (
    (r"controller == (\w+)", lambda m, config, stage: m.group(1) == config.controller),
    (r"resolution != 0\.0", lambda m, config, stage: config.encoder),
    (r"delay != 0", lambda m, config, stage: config.delay),
    (r"lag != 0\.0", lambda m, config, stage: config.lag),
    (r"friction", lambda m, config, stage: config.friction),
    (r"k != 0", lambda m, config, stage: True),
    (r"k == 0", lambda m, config, stage: False),
    (r"ws\[\d+ \+ j\] == 0\.0", lambda m, config, stage: False),  # ALIVE == 0: a dead lane
    (r"not ok", lambda m, config, stage: False),
    (r"record and .*", lambda m, config, stage: False),
    (r"abs\(command0\) > tau_max or .*", lambda m, config, stage: False),  # saturated
    (r"died", lambda m, config, stage: False),
    (r"alive == 0 or k \+ 1 == K", lambda m, config, stage: False),
    (r"stage == (\d)", lambda m, config, stage: stage == int(m.group(1))),
    (r"stage == (\d) or stage == (\d)", lambda m, config, stage: stage in (int(m.group(1)), int(m.group(2)))),
)


def takes(test: ast.expr, config: Config, stage: int | None) -> bool:
    text = ast.unparse(test)
    for pattern, rule in BRANCHES:
        match = re.fullmatch(pattern, text)
        if match:
            return rule(match, config, stage)
    raise ValueError(f"no rule for the kernel's branch `{text}`: add one to BRANCHES")


class _Counter:
    """Counts one function's lane-loop operations for a configuration (and an RK4 stage for `_rk`)."""

    def __init__(self, functions: dict[str, ast.FunctionDef], config: Config, stage: int | None):
        self.functions, self.config, self.stage = functions, config, stage
        self.counts: Counter = Counter()

    def statements(self, body, in_lane: bool):
        for statement in body:
            self.statement(statement, in_lane)

    def statement(self, node, in_lane: bool):
        if isinstance(node, ast.For):
            lane_loop = isinstance(node.iter, ast.Call) and ast.unparse(node.iter) in ("range(LANES)", "range(8)")
            if lane_loop or in_lane:
                self.statements(node.body, True)
        elif isinstance(node, ast.If):
            self.statements(node.body if takes(node.test, self.config, self.stage) else node.orelse, in_lane)
        elif isinstance(node, (ast.Assign, ast.AugAssign, ast.Expr, ast.Return)) and in_lane:
            if isinstance(node, ast.AugAssign):
                self.binary(node.op, node.target, node.value)
            if node.value is not None:
                self.expression(node.value)
            for target in getattr(node, "targets", ()):
                self.expression(target)

    def binary(self, op, left, right):
        if not (_integer(left) and _integer(right)):
            self.counts[_BINARY.get(type(op), type(op).__name__.lower())] += 1

    def expression(self, node):
        if isinstance(node, ast.BinOp):
            self.binary(node.op, node.left, node.right)
            self.expression(node.left)
            self.expression(node.right)
        elif isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                self.counts["neg"] += 1
            self.expression(node.operand)
        elif isinstance(node, ast.Compare):
            self.counts["compare"] += len(node.ops)
            self.expression(node.left)
            for comparator in node.comparators:
                self.expression(comparator)
        elif isinstance(node, ast.BoolOp):
            for value in node.values:
                self.expression(value)
        elif isinstance(node, ast.IfExp):
            self.expression(node.body if takes(node.test, self.config, self.stage) else node.orelse)
        elif isinstance(node, ast.Call):
            self.call(node)
        elif isinstance(node, ast.Subscript):
            self.expression(node.value)  # the index is integer arithmetic: not counted
        elif isinstance(node, (ast.Tuple, ast.List)):
            for item in node.elts:
                self.expression(item)

    def call(self, node: ast.Call):
        name = ast.unparse(node.func).removeprefix("math.")
        if name in ("sqrt", "floor"):
            self.counts[name] += 1
        elif name in _LIBM:
            self.counts[f"libm {name}"] += 1
        elif name in self.functions and name not in _FREE:  # a helper numba inlines (_fuzzy)
            inner = _Counter(self.functions, self.config, self.stage)
            inner.statements(self.functions[name].body, True)
            self.counts.update(inner.counts)
        elif name not in _FREE:
            raise ValueError(f"no rule for the call `{name}` in the kernel")
        for argument in node.args:
            self.expression(argument)


def _integer(node) -> bool:
    if isinstance(node, ast.Constant):
        return isinstance(node.value, int) and not isinstance(node.value, bool)
    if isinstance(node, ast.Name):
        return node.id in _INTEGER_NAMES
    if isinstance(node, ast.BinOp):
        return _integer(node.left) and _integer(node.right)
    if isinstance(node, ast.Call):
        return ast.unparse(node.func) in ("int", "len") or (
            ast.unparse(node.func) in ("min", "max") and all(_integer(a) for a in node.args)
        )
    return False


def functions_of(source: str) -> dict[str, ast.FunctionDef]:
    return {node.name: node for node in ast.parse(source).body if isinstance(node, ast.FunctionDef)}


def count_pass(source: str, name: str, config: Config = DEFAULT, stage: int | None = None) -> Counter:
    """The operations one live lane runs in pass `name` of the kernel `source` (stage: `_rk`'s)."""
    functions = functions_of(source)
    counter = _Counter(functions, config, stage)
    counter.statements(functions[name].body, False)
    return counter.counts


def step_passes(source: str, config: Config = DEFAULT) -> list[tuple[str, int | None]]:
    """The passes one sample of `_block` runs, in order, as (pass, RK4 stage or None), read from its
    loop over the samples k (its first statement `for k in range(K)`)."""
    block = functions_of(source)["_block"]
    loop = next(node for node in block.body if isinstance(node, ast.For) and ast.unparse(node.target) == "k")
    passes: list[tuple[str, int | None]] = []

    def walk(body, stage):
        for node in body:
            if isinstance(node, ast.If):
                walk(node.body if takes(node.test, config, stage) else node.orelse, stage)
            elif isinstance(node, ast.For):
                bounds = [ast.literal_eval(a) for a in node.iter.args]
                for value in range(*bounds):
                    walk(node.body, value)
            else:
                for call in (n for n in ast.walk(node) if isinstance(n, ast.Call)):
                    name = ast.unparse(call.func)
                    if name.startswith("_"):
                        argument = ast.unparse(call.args[1]) if name == "_rk" else None
                        passes.append((name, None if argument is None else int(eval(argument, {"stage": stage}))))

    walk(loop.body, None)
    return passes


def per_step(source: str, config: Config = DEFAULT) -> tuple[dict[tuple[str, int | None], Counter], Counter]:
    """({(pass, stage): its counts per call}, the total of one individual-step)."""
    per_pass, total = {}, Counter()
    for name, stage in step_passes(source, config):
        counts = per_pass.setdefault((name, stage), count_pass(source, name, config, stage))
        total.update(counts)
    return per_pass, total


def flops(counts: Counter) -> int:
    return sum(counts[name] for name in FLOPS)


def print_count(source: str, config: Config) -> int:
    per_pass, total = per_step(source, config)
    passes = step_passes(source, config)
    print(f"flops of one individual-step, counted from {KERNEL.relative_to(ROOT)} ({config}):")
    print(
        "{:<10} {:>5} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5}  {}".format(
            "pass", "calls", "flops", "add", "sub", "mul", "div", "sqrt", "neg", "not flops: libm calls, floor"
        )
    )
    rows = [
        (name + (f"({stage})" if stage is not None else ""), passes.count((name, stage)), counts)
        for (name, stage), counts in per_pass.items()
    ]
    for label, calls, counts in rows + [("one step", "", total)]:
        others = ", ".join(
            f"{key.removeprefix('libm ')} {value}"
            for key, value in sorted(counts.items())
            if key.startswith("libm") or key == "floor"
        )
        print(
            f"{label:<10} {calls!s:>5} {flops(counts):>6} "
            + " ".join(f"{counts[key]:>5}" for key in ("add", "sub", "mul", "div", "sqrt", "neg"))
            + f"  {others}"
        )
    print(f"(and {total['compare']} comparisons; math.sin and math.cos of one angle compile to one sincos)")
    return flops(total)


def measure(threads_available: int) -> dict[tuple[int, int], tuple[float, float, int]]:
    """{(lanes, threads): (best wall [s], best CPU time of the process's threads [s], individual-steps)}."""
    spiral = sim.Scenario(controller="model_based", trajectory="spiral", engine="compiled")
    K = spiral.prepared.t.shape[0]
    cases = {
        100: ([spiral.prepared], np.zeros(100, dtype=np.int64)),
        800: ([s.prepared for s in robust_scenarios(spiral)], np.repeat(np.arange(8, dtype=np.int64), 100)),
    }
    compiled.warm_up()
    best = {}
    for _ in range(ROUNDS):
        for lanes, (prepared, lane_scenario) in cases.items():
            gains = check_gains("model_based", {name: np.full((lanes, 6), v) for name, v in STABLE.items()})
            for threads in sorted({1, min(2, threads_available)}):
                numba.set_num_threads(threads)
                wall, cpu = time.perf_counter(), time.process_time()
                sums, _ = compiled.run_lanes(prepared, "model_based", gains, lane_scenario)
                wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
                if np.any(sums.diverged_at < K):
                    raise RuntimeError("a stable lane diverged: the rate would count steps not run")
                previous = best.get((lanes, threads), (np.inf, np.inf, lanes * K))
                best[(lanes, threads)] = (min(wall, previous[0]), min(cpu, previous[1]), lanes * K)
    numba.set_num_threads(threads_available)
    return best


ROUNDS = 5


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count-only", action="store_true", help="print the count and stop")
    args = parser.parse_args(argv)
    per_step_flops = print_count(KERNEL.read_text(), Config())
    if args.count_only:
        return
    print()
    cpu = kernel_peak.read_cpu()
    loop = kernel_peak.FmaLoop(cpu.width)
    one, every = kernel_peak.measured_peak(loop, 1), kernel_peak.measured_peak(loop, cpu.cores)
    print("\n".join(kernel_peak.describe(cpu, one, every)))
    print(f"load average before the kernel's runs: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print()
    threads_available = numba.config.NUMBA_NUM_THREADS
    best = measure(threads_available)
    print("the kernel, default scenario, stable gains (best of", ROUNDS, "alternated rounds):")
    print(
        "{:>6} {:>7} {:>9} {:>8} {:>19} {:>21} {:>12} {:>12} {:>12}".format(
            "lanes",
            "threads",
            "wall [s]",
            "CPU [s]",
            "individual-steps/s",
            "steps per CPU-second",
            "GFLOP/CPU-s",
            "of nominal",
            "of measured",
        )
    )
    for (lanes, threads), (wall, cpu_time, steps) in sorted(best.items()):
        per_cpu = steps / cpu_time * per_step_flops  # flop per second of one core's time
        print(
            f"{lanes:>6} {threads:>7} {wall:>9.4f} {cpu_time:>8.4f} {steps / wall:>19,.0f} {steps / cpu_time:>21,.0f}"
            f" {per_cpu / 1e9:>12.2f} {per_cpu / (cpu.nominal_peak / cpu.cores):>12.1%} {per_cpu / one.cpu:>12.1%}"
        )
    print(
        "(the fractions: flops per CPU-second against one core's nominal peak and its measured FMA loop's; on a"
        " quiet machine the wall rate of 2 threads is twice a core's)"
    )
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
