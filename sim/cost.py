"""The cost of Eq. 12, the joint error e_MS of Eq. 13, the divergence penalty and the torque effort.

Both engines accumulate per individual, as running sums in sample order, the raw sums below; this
module turns them into the reported figures, so the two engines share one definition of the cost.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["LoopSums", "divergence_penalty", "summarise"]

RAD_TO_DEG = 180.0 / np.pi


class LoopSums(NamedTuple):
    """What a closed-loop engine returns for a batch of N individuals over K samples."""

    cost_sum: np.ndarray  # (N,) Σ_k Σ_i (ψ_ref - ψ)² + (X_ref - X)², SI units
    joint_sq_deg: np.ndarray  # (N,) Σ_k Σ_i (ψ_ref - ψ)² [deg²]
    diverged_at: np.ndarray  # (N,) int: the sample k_div of divergence, K when the loop stayed stable
    torque_peak: np.ndarray  # (N, 6) max_k |τ| [N·m]
    torque_sq: np.ndarray  # (N, 6) Σ_k τ² [N²·m²]


def divergence_penalty(K: int, diverged_at: np.ndarray) -> np.ndarray:
    """J = K (6π² + 40) (2 - k_div / K): above any stable run's cost, larger the earlier it diverged.

    A stable run's cost is below K (6π² + 40): each joint error stays within π and each pose
    error component is bounded by the workspace.
    """
    return K * (6.0 * np.pi**2 + 40.0) * (2.0 - np.asarray(diverged_at, dtype=float) / K)


def summarise(sums: LoopSums, K: int) -> dict:
    """Cost (N,), e_ms (N,) [deg²], diverged (N,) bool, torque_peak and torque_rms (N, 6) [N·m]."""
    diverged = sums.diverged_at < K
    cost = np.where(diverged, divergence_penalty(K, sums.diverged_at), sums.cost_sum)
    e_ms = np.where(diverged, np.inf, sums.joint_sq_deg / (6.0 * K))
    samples = np.maximum(np.minimum(sums.diverged_at, K), 1)[:, None]
    torque_rms = np.sqrt(sums.torque_sq / samples)
    return {
        "cost": cost,
        "e_ms": e_ms,
        "diverged": diverged,
        "diverged_at": sums.diverged_at.copy(),
        "torque_peak": sums.torque_peak.copy(),
        "torque_rms": torque_rms,
    }
