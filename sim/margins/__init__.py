"""Stability margins of the linearised loops, and the gain drift measured on the nonlinear plant.

`linearise` (the plant frozen at poses along the reference, its zero-order hold), `loop` (the
discrete loop: hold, delay, the controller's linear form, the lag; the gain sets), `frequency` (the
batched frequency responses and the grid), `disk` (disk and classical margins, the multi-loop
bound), `simplex` (the multi-loop bound's polish on all the gain sets at once), `loci` (where the
characteristic loci cross the unit circle: each pose's delay margin), `stability` (spectral
radius, loop-gain factor range, delay margin), `report` (`loop_margins`), `curves` (one gain set's
disk margins against frequency and along the path, `disk_margin_curves`), `drift` (`gain_drift`),
`boundary` (where the nonlinear plant itself turns unstable, the check of the margins).

The population bound a margin constraint checks: `population` (`PopulationMargins`: the grid, the
refinement, stability), `shared` (what it computes once for a law with the same gains on each
joint), `bound_kernels` (its grid's and refinement's numba kernels), `bound_stability` (its
stability stage: Gershgorin's discs in the plant's modes, compiled), `schur` (the compiled Schur form
and eigenvectors of its small blocks). docs/model.md, "Stability
margins".
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "report": ["loop_margins", "METHOD", "MAX_DELAY_SAMPLES"],
        "drift": ["gain_drift", "FACTORS"],
        "linearise": ["FrozenPlant", "frozen_plant"],
        "boundary": ["factor_boundary", "delay_boundary", "held_path", "limiting_poses"],
        "curves": ["disk_margin_curves", "DiskCurves", "LoopParts"],
    },
)
