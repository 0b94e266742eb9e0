"""Numbers recorded on another machine, compared to 1e-9.

A recorded history or result holds this code's numbers from the machine that recorded them. On
one machine the engines are bit for bit reproducible (the resume and batch-invariance tests say
so), but another CPU's vector instructions and libm round differently in the last bits (seen:
1e-14 relative between an AVX-512 and an AVX2 machine), so a recording is compared to 1e-9, the
project's tolerance across machines, with integers and text exact.
"""

from __future__ import annotations

from typing import Any

import pytest

__all__ = ["ACROSS_MACHINES", "approx_recorded"]

ACROSS_MACHINES = 1e-9
"""Relative tolerance of a number recorded on another machine."""


def approx_recorded(tree: Any, *, from_hex: bool = False) -> Any:
    """`tree` (JSON: dicts, lists, numbers, text) with every float replaced by `pytest.approx` to
    `ACROSS_MACHINES`; with `from_hex`, strings are `float.hex()` values and become floats first."""
    if isinstance(tree, dict):
        return {key: approx_recorded(value, from_hex=from_hex) for key, value in tree.items()}
    if isinstance(tree, list):
        return [approx_recorded(value, from_hex=from_hex) for value in tree]
    if from_hex and isinstance(tree, str):
        tree = float.fromhex(tree)
    if isinstance(tree, float):
        return pytest.approx(tree, rel=ACROSS_MACHINES, abs=0.0)
    return tree
