"""Variants of the generated kernel's source for `benchmarks/kernel_ab.py`: experiments, not kernels.

- `lanes_text(N)`: this checkout's generator writing blocks of N lanes (each lane's operations,
  so its bits, unchanged);
- `interleave_text(text, G)`: the straight-line stage passes (`_prepare`, `_finish`, `_rk`) with
  their lane loop split into G groups that run side by side: the loop runs over LANES / G lanes
  and each statement is written G times, group g's locals renamed and its workspace offsets moved
  by g · LANES / G. Each lane's operations and their order are unchanged (bits too); LLVM gets G
  independent chains of packed instructions to overlap instead of one, against the latency of the
  divisions, square roots and the Cholesky factor's chain;
- `vector_trig_text(text)`: `_trig`'s libm sin and cos replaced by a polynomial LLVM can vectorise
  (`VECTOR_TRIG`: fdlibm's kernels after a Cody-Waite reduction, within about an ulp of libm): a
  bound on what SIMD sines and cosines would give, whose last bits differ from libm's.
"""

from __future__ import annotations

import ast
import copy
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.engines.compiled import generate  # noqa: E402
from sim.engines.compiled.templates import layout, legs, loop, solve  # noqa: E402

STRAIGHT_PASSES = ("_prepare", "_finish", "_rk")
"""The passes whose lane loop is straight-line code, which `interleave_text` may split."""

VECTOR_TRIG = '''
@njit(cache=True, error_model="numpy", inline="always")
def _sincos_poly(x):
    """(sin x, cos x) without libm: x = q π/2 + r (Cody-Waite, three parts), fdlibm's kernels on r."""
    q = math.floor(x * 0.6366197723675814 + 0.5)
    r = ((x - q * 1.57079632673412561417) - q * 6.07710050630396597660e-11) - q * 2.02226624871116645580e-21
    z = r * r
    s = r + r * z * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03 + z * (
        -1.98412698298579493134e-04 + z * (2.75573137070700676789e-06 + z * (
        -2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))))
    c = 1.0 - 0.5 * z + z * z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * (
        2.48015872894767294178e-05 + z * (-2.75573143513906633035e-07 + z * (
        2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))))
    quadrant = q - 4.0 * math.floor(q * 0.25)
    odd = quadrant == 1.0 or quadrant == 3.0
    sine = c if odd else s
    cosine = s if odd else c
    if quadrant >= 2.0:
        sine = -sine
    if quadrant == 1.0 or quadrant == 2.0:
        cosine = -cosine
    return sine, cosine
'''


def lanes_text(lanes: int) -> str:
    """The kernel this checkout's generator writes with full blocks of `lanes` lanes (its narrow blocks
    as they are)."""
    modules = [module for module in (layout, legs, loop, solve, generate) if hasattr(module, "LANES")]
    saved_lanes, saved_width = [module.LANES for module in modules], layout._widths[0]
    try:
        for module in modules:
            module.LANES = lanes
        layout._widths[0] = lanes  # the width the templates write when no narrower one is asked for
        return generate.render()
    finally:
        for module, value in zip(modules, saved_lanes, strict=True):
            module.LANES = value
        layout._widths[0] = saved_width


def _function_span(text: str, name: str) -> tuple[int, int]:
    """(start, end) of the decorated top-level function `name` in `text`, decorator included."""
    match = re.search(rf"^@njit[^\n]*\ndef {name}\(", text, flags=re.MULTILINE)
    if match is None:
        raise ValueError(f"the kernel has no function {name}")
    end = text.find("\n\n\n", match.start())
    return match.start(), len(text) if end < 0 else end


class _Group(ast.NodeTransformer):
    """A lane loop's statement for group g: its locals suffixed, `ws[c + j]` moved by `shift`."""

    def __init__(self, local_names: set[str], suffix: str, shift: int):
        self.local_names, self.suffix, self.shift = local_names, suffix, shift

    def visit_Name(self, node):
        if node.id in self.local_names:
            return ast.copy_location(ast.Name(id=node.id + self.suffix, ctx=node.ctx), node)
        return node

    def visit_Subscript(self, node):
        self.generic_visit(node)
        index = node.slice
        if (
            isinstance(node.value, ast.Name)
            and node.value.id == "ws"
            and isinstance(index, ast.BinOp)
            and isinstance(index.op, ast.Add)
            and isinstance(index.left, ast.Constant)
            and isinstance(index.right, ast.Name)
            and index.right.id == "j"
        ):
            node.slice = ast.BinOp(left=ast.Constant(index.left.value + self.shift), op=ast.Add(), right=index.right)
        elif isinstance(node.value, ast.Name) and node.value.id == "ws":
            raise ValueError(f"a workspace access the split cannot move: {ast.unparse(node)}")
        return node


class _SplitLaneLoops(ast.NodeTransformer):
    def __init__(self, lanes: int, groups: int):
        if lanes % groups:
            raise ValueError(f"{lanes} lanes do not split into {groups} groups")
        self.lanes, self.groups = lanes, groups

    def visit_For(self, node):
        self.generic_visit(node)
        if ast.unparse(node.iter) not in (f"range({self.lanes})", "range(LANES)"):
            return node
        width = self.lanes // self.groups
        local_names = {
            target.id
            for statement in node.body
            for target in ast.walk(statement)
            if isinstance(target, ast.Name) and isinstance(target.ctx, ast.Store)
        }
        body = []
        for statement in node.body:
            if not isinstance(statement, ast.Assign):
                raise ValueError(f"a lane loop statement the split cannot copy: {ast.unparse(statement)}")
            for g in range(self.groups):
                suffix = f"_g{g}" if g else ""
                body.append(_Group(local_names, suffix, g * width).visit(copy.deepcopy(statement)))
        node.iter = ast.parse(f"range({width})").body[0].value
        node.body = body
        return node


def interleave_text(text: str, groups: int, passes=STRAIGHT_PASSES) -> str:
    """`text` with the lane loops of `passes` split into `groups` interleaved groups (module docstring)."""
    lanes = int(re.search(r"^LANES = (\d+)$", text, flags=re.MULTILINE).group(1))
    for name in passes:
        start, end = _function_span(text, name)
        tree = ast.parse(text[start:end])
        function = _SplitLaneLoops(lanes, groups).visit(tree)
        ast.fix_missing_locations(function)
        text = text[:start] + ast.unparse(function) + text[end:]
    return text


def vector_trig_text(text: str) -> str:
    """`text` with `_trig`'s math.cos/math.sin pairs replaced by `_sincos_poly` (module docstring)."""
    start, end = _function_span(text, "_trig")
    out = []
    for line in text[start:end].splitlines():
        match = re.match(r"^(\s*)(ws\[\d+ \+ j\]) = math\.(cos|sin)\((\w+)\)", line)
        if match is None:
            out.append(line)
        elif match.group(3) == "cos":
            indent, target, _, angle = match.groups()
            out += [f"{indent}s_{angle}, c_{angle} = _sincos_poly({angle})", f"{indent}{target} = c_{angle}"]
        else:
            indent, target, _, angle = match.groups()
            out.append(f"{indent}{target} = s_{angle}")
    body = "\n".join(out)
    if re.search(r"math\.(sin|cos)\(", body):
        raise ValueError("_trig still calls libm after the replacement")
    return text[:start] + VECTOR_TRIG.lstrip("\n") + "\n\n" + body + text[end:]
