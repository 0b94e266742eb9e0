"""What a real joint encoder adds to the true angle: noise, quantisation and a measurement delay.

The measured angle at sample k is m(k) = q(ψ(k) + n(k)), q rounding to the nearest multiple of the
encoder resolution r (q = identity for r = 0), and the controller sees m(max(k - d, 0)) after a
delay of d whole samples (docs/model.md, "The actuator and the sensor"). Both are `sim.Scenario`
fields, off by default.
"""

from __future__ import annotations

import numpy as np

__all__ = ["quantise", "DelayLine"]


def quantise(angle, resolution: float):
    """The nearest encoder level r·floor(angle/r + 1/2) (ties upward) [rad]; `angle` itself for r = 0.

    angle: (..., 6) [rad]; resolution r [rad]. The compiled kernel writes the same expression out.
    """
    if resolution == 0.0:
        return angle
    return np.floor(angle / resolution + 0.5) * resolution


class DelayLine:
    """The last d + 1 measurements of a batch, (d + 1, N, 6) [rad], so that `push` returns m(max(k - d, 0)).

    Slot k mod (d + 1) holds m(k); before sample d, slot 0 still holds the first measurement m(0).
    """

    def __init__(self, delay: int, n: int):
        self.delay = delay
        self.history = np.zeros((delay + 1, n, 6))

    def push(self, k: int, measured):
        """Store m(k) (N, 6) and return the measurement of sample max(k - d, 0), (N, 6)."""
        if self.delay == 0:
            return measured
        depth = self.delay + 1
        self.history[k % depth] = measured
        return self.history[max(k - self.delay, 0) % depth].copy()

    def keep(self, index) -> None:
        """Drop the individuals that left the batch: keep rows `index` (as `law.keep` does)."""
        self.history = self.history[:, index]
