"""The templates `sim.engines.compiled.generate` writes the kernel from: layouts, stage passes, loops.

`layout` (parameters, workspace slots, `Source`), `legs` (the `_trig` and `_prepare` passes, leg
kinematics), `solve` (mass matrix, Cholesky, bias, `_finish`, `_rk`) and `loop` (`_sample`, the
helpers, `_block`, `run_blocks`).
"""
