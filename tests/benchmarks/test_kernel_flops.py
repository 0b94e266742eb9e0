"""benchmarks/kernel_flops.py and kernel_peak.py: the flop count of the generated kernel against
RK4's arithmetic and hand-counted sources, the passes of a step read from `_block`, and the
nominal peak from /proc/cpuinfo texts."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.helpers.benchmarks import load_benchmark

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def flops():
    yield load_benchmark("kernel_flops")
    del sys.modules["benchmarks_kernel_flops"]


@pytest.fixture(scope="module")
def peak():
    yield load_benchmark("kernel_peak")
    del sys.modules["benchmarks_kernel_peak"]


@pytest.fixture(scope="module")
def kernel():
    return (ROOT / "sim" / "engines" / "compiled" / "_kernel.py").read_text()


def test_a_step_is_one_sample_pass_and_four_rk4_stages(flops, kernel):
    passes = flops.step_passes(kernel)
    assert passes.count(("_sample", None)) == 1
    for name in ("_trig", "_prepare", "_finish"):
        assert passes.count((name, None)) == 4
    assert [stage for name, stage in passes if name == "_rk"] == [1, 2, 3, 4]
    assert ("_coulomb", None) not in passes
    with_friction = flops.step_passes(kernel, flops.Config(friction=True))
    assert with_friction.count(("_coulomb", None)) == 4


def test_the_rk4_bookkeeping_counts_as_rk4s_arithmetic(flops, kernel):
    """12 state components (pose and rates): stage 1 forms y + h/2 k (a mul, an add each); stages 2
    and 3 also add 2 k to the running sum; stage 4 forms y + h/6 (sum + k4)."""
    count = {stage: flops.count_pass(kernel, "_rk", stage=stage) for stage in (1, 2, 3, 4)}
    assert (count[1]["mul"], count[1]["add"], flops.flops(count[1])) == (12, 12, 24)
    assert flops.flops(count[2]) == flops.flops(count[3]) == 48
    assert (count[4]["mul"], count[4]["add"], flops.flops(count[4])) == (12, 24, 36)


def test_the_counter_counts_float_operations_of_the_taken_branches(flops):
    source = """
def _pass(ws, controller, k):
    half = 0.5 * k
    for j in range(8):
        a = ws[16 + j] * ws[24 + j] - 1.0
        b = -a / math.sqrt(a) + (a if k == 0 else 2.0 * a)
        if controller == PID:
            ws[8 * 2 + j] = a * b
        elif controller == MODEL_BASED:
            ws[8 + j] = _fuzzy(a, b) + math.atan2(a, b)
        n = int(a) + 1


def _fuzzy(E, DE):
    return (E + 1.0) * DE
"""
    counts = flops.count_pass(source, "_pass")
    # a = x*y - 1; b = -a / sqrt(a) + 2a (k != 0); MODEL_BASED: _fuzzy's add and mul, + atan2, the sum
    assert (counts["mul"], counts["sub"], counts["div"], counts["sqrt"], counts["add"]) == (3, 1, 1, 1, 3)
    assert counts["neg"] == 1 and counts["libm atan2"] == 1
    assert flops.flops(counts) == 9  # the integer `n` and the per-block `half` are not counted
    pid = flops.count_pass(source, "_pass", flops.Config(controller="PID"))
    assert flops.flops(pid) == 7


def test_a_branch_without_a_rule_stops_the_count(flops):
    source = "def _pass(ws, mystery):\n    for j in range(8):\n        if mystery > 1:\n            ws[j] = 1.0\n"
    with pytest.raises(ValueError, match="mystery > 1"):
        flops.count_pass(source, "_pass")


def test_the_documented_count_is_the_counters(flops, kernel):
    per_pass, total = flops.per_step(kernel)
    page = " ".join((ROOT / "docs" / "architecture.md").read_text().split())
    assert f"{flops.flops(total):,} flops per individual-step" in page
    assert f"each stage's `_prepare` {flops.flops(per_pass[('_prepare', None)]):,} of them" in page
    sines, cosines, atan2 = total["libm sin"], total["libm cos"], total["libm atan2"]
    assert f"{sines} sines and {cosines} cosines ({sines} `sincos` calls) and {atan2} `atan2`" in page


CPUINFO = """processor\t: {i}
vendor_id\t: {vendor}
cpu family\t: {family}
model\t\t: {model}
model name\t: Test CPU
physical id\t: 0
core id\t\t: {core}
cpu MHz\t\t: 2500.000
flags\t\t: fpu sse2 {flags}
"""


def _cpuinfo(flags: str, cores: int = 2, threads_per_core: int = 1, vendor="GenuineIntel", family=6, model=85):
    blocks = [
        CPUINFO.format(i=i, core=i // threads_per_core, flags=flags, vendor=vendor, family=family, model=model)
        for i in range(cores * threads_per_core)
    ]
    return "\n".join(blocks)


@pytest.mark.parametrize(
    ("flags", "per_cycle"), [("avx avx2 fma", 16), ("avx avx2 fma avx512f", 32), ("avx", 8), ("", 4)]
)
def test_the_nominal_peak_is_cores_clock_and_flops_per_cycle(peak, flags, per_cycle):
    cpu = peak.read_cpu(_cpuinfo(flags, cores=2, threads_per_core=2))
    assert cpu.cores == 2  # hyperthreads share a core's pipes
    assert cpu.flops_per_cycle == per_cycle
    assert cpu.nominal_peak == pytest.approx(2 * 2.5e9 * per_cycle)


def test_zen1_counts_one_256_bit_pipe(peak):
    zen1 = peak.read_cpu(_cpuinfo("avx avx2 fma", vendor="AuthenticAMD", family=0x17, model=0x01))
    zen2 = peak.read_cpu(_cpuinfo("avx avx2 fma", vendor="AuthenticAMD", family=0x17, model=0x31))
    assert (zen1.flops_per_cycle, zen2.flops_per_cycle) == (8, 16)


def test_the_fma_loop_compiles_to_its_chains_of_packed_fmas(peak):
    loop = peak.FmaLoop(4, chains=6)
    assert loop.packed_fmas() == 6
    assert loop.flops(1000) == 2 * 4 * 6 * 1000
    assert loop.run(1000) > 0.0
