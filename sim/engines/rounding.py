"""How this machine rounds the simulation: a fingerprint of the compiled engine's numbers.

On one machine the engines are bit for bit reproducible; another CPU's vector units and libm may
round the last bits differently (seen: 1e-14 relative between two machines of the same make and
different generations, in the first generation of a job). A genetic algorithm amplifies such bits:
a job's later generations, its shipped gains and everything computed from them then differ. So a
record of a whole job, or a table computed from such jobs, is reproducible only where the engine
rounds as it did where the record was made, and says so with `fingerprint()`.
"""

from __future__ import annotations

import functools
import hashlib

import numpy as np

__all__ = ["fingerprint"]

_DRAWS = 16  # gain sets per controller, log-uniform in its default box
_DURATION = None  # [s] the whole default spiral (2 s), with noise


@functools.cache
def fingerprint() -> str:
    """12 hex digits: a hash of every bit of the compiled engine's cost and e_MS for `_DRAWS` gain
    sets of each controller and form (drawn in its default box, seed 0) on the default
    spiral (2 s) at σ = 1e-3 rad, noise seed 0. Two machines with the same fingerprint gave the
    same bits here, the trigonometry, the saturation and the divergence checks included."""
    from .. import Scenario, evaluate
    from ..names import DEFAULT_BOXES

    digest = hashlib.sha256()
    rng = np.random.default_rng(0)
    for (controller, form), box in DEFAULT_BOXES.items():
        changes = {"fic_form": form} if form else {}
        scenario = Scenario(
            controller=controller, duration=_DURATION, noise_std=1e-3, seed=0, engine="compiled", **changes
        )
        gains = {name: np.repeat(10.0 ** rng.uniform(lo, hi, (_DRAWS, 1)), 6, axis=1) for name, (lo, hi) in box.items()}
        result = evaluate(scenario, gains)
        for values in (result.cost, result.e_ms):
            digest.update(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return digest.hexdigest()[:12]
