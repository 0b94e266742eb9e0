"""Stability margins of the linearised loops, and the gain drift measured on the nonlinear plant.

`linearise` (the plant frozen at poses along the reference, its zero-order hold), `loop` (the
discrete loop: hold, delay, the controller's linear form, the lag; the gain sets), `frequency` (the
batched frequency responses and the grid), `disk` (disk and classical margins, the multi-loop
bound; `simplex`, its polish on all the gain sets at once), `loci` (where the characteristic loci
cross the unit circle: each pose's delay margin), `stability` (spectral radius, loop-gain factor
range, delay margin), `report`
(`loop_margins`), `drift` (`gain_drift`), `boundary` (where the nonlinear plant itself turns unstable,
the check of the margins). docs/model.md, "Stability margins".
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
