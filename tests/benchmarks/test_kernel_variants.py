"""benchmarks/kernel_variants.py and kernel_simd.py's census, on text: the variants of the kernel the
side-by-side benchmark compiles are what they say, and the census counts what it says."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

from tests.helpers.benchmarks import load_benchmark

ROOT = Path(__file__).resolve().parents[2]
KERNEL = (ROOT / "sim" / "engines" / "compiled" / "_kernel.py").read_text()


@pytest.fixture(scope="module")
def variants():
    yield load_benchmark("kernel_variants")
    del sys.modules["benchmarks_kernel_variants"]


def _function(text: str, name: str) -> ast.FunctionDef:
    return next(node for node in ast.parse(text).body if isinstance(node, ast.FunctionDef) and node.name == name)


def test_the_generator_at_the_kernels_lanes_writes_the_committed_kernel(variants):
    assert variants.lanes_text(8) == KERNEL
    sixteen = variants.lanes_text(16)
    assert "LANES = 16" in sixteen and "for j in range(16):" in sixteen and "for j in range(8):" not in sixteen


def test_interleaving_writes_each_statement_once_per_group_with_its_lanes_moved(variants):
    split = variants.interleave_text(KERNEL, 2)
    compile(split, "split", "exec")
    before, after = _function(KERNEL, "_finish"), _function(split, "_finish")
    (loop_before,) = [n for n in before.body if isinstance(n, ast.For)]
    (loop_after,) = [n for n in after.body if isinstance(n, ast.For)]
    assert ast.unparse(loop_after.iter) == "range(4)"
    assert len(loop_after.body) == 2 * len(loop_before.body)
    first, second = (ast.unparse(s) for s in loop_after.body[:2])
    assert first == ast.unparse(loop_before.body[0])
    offsets = [int(o) for o in re.findall(r"ws\[(\d+) \+ j\]", first)]
    assert [int(o) for o in re.findall(r"ws\[(\d+) \+ j\]", second)] == [o + 4 for o in offsets]
    assert second.startswith("s0_g1 = ")
    # the passes with libm calls or per-lane branches keep their loops
    assert ast.unparse(_function(split, "_sample")) == ast.unparse(_function(KERNEL, "_sample"))
    assert ast.unparse(_function(split, "_trig")) == ast.unparse(_function(KERNEL, "_trig"))


def test_a_split_that_does_not_divide_the_lanes_is_refused(variants):
    with pytest.raises(ValueError, match="do not split"):
        variants.interleave_text(KERNEL, 3)


def test_the_vector_trig_bound_calls_no_libm_in_trig(variants):
    text = variants.vector_trig_text(KERNEL)
    compile(text, "trig", "exec")
    trig = ast.unparse(_function(text, "_trig"))
    assert "math.sin" not in trig and "math.cos" not in trig and trig.count("_sincos_poly(") == 3
    assert ast.unparse(_function(text, "_prepare")) == ast.unparse(_function(KERNEL, "_prepare"))


def test_the_census_counts_packed_scalar_and_fused_arithmetic():
    simd = load_benchmark("kernel_simd")
    asm = "\n".join(
        (
            "vmulpd %ymm1, %ymm2, %ymm3",
            "vaddpd %xmm1, %xmm2, %xmm3",
            "vfmadd231pd %ymm0, %ymm1, %ymm2",
            "vmulsd %xmm1, %xmm2, %xmm3",
            "vsqrtsd %xmm1, %xmm2, %xmm3",
            "vxorpd %ymm0, %ymm0, %ymm0",
            "movabsq $sincos, %rax",
            "movabsq $atan2, %rax",
        )
    )
    counts = simd.census(asm)
    assert (counts["packed ymm"], counts["packed xmm"], counts["scalar sd"], counts["fma"]) == (2, 1, 2, 1)
    assert (counts["sincos"], counts["atan2"], counts["sin"], counts["cos"]) == (1, 1, 0, 0)
    del sys.modules["benchmarks_kernel_simd"]
