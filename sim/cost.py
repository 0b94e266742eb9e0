"""The cost of Eq. 12, the joint error e_MS of Eq. 13, the divergence penalty, the effort and the saturation.

One definition for both engines: the numpy engine calls `sample_cost` and `sample_joint_sq_deg`
at every sample, and the compiled engine's generator writes out the very same expressions by
calling them on symbols (`sim.engines.compiled.templates.layout.Terms`), so the two add the same
terms in the same order. `sample_saturated` is the clipping test both engines count (the kernel
writes it out joint by joint). Both engines accumulate the per-sample terms per individual, as
running sums in sample order (`LoopSums`); `summarise` turns those into the reported figures,
`effort` among them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "LoopSums",
    "divergence_penalty",
    "effort",
    "sample_cost",
    "sample_joint_sq_deg",
    "sample_saturated",
    "squared_sum",
    "summarise",
]

RAD_TO_DEG = 180.0 / np.pi


def squared_sum(d):
    """Σ_i d_i² over the last axis, left to right, so a row's sum never depends on the batch.

    d: (..., n) -> (...). Only indexing, `*` and `+` are used, so the compiled engine's generator
    can call it on symbols to write the same sum out as source text.
    """
    total = d[..., 0] * d[..., 0]
    for i in range(1, d.shape[-1]):
        total = total + d[..., i] * d[..., i]
    return total


def sample_cost(joint_error, pose_error):
    """Eq. 12's term of one sample k: Σ_i (ψ_ref,i(k) - ψ_i(k))² + Σ_i (X_ref,i(k) - X_i(k))².

    joint_error: (N, 6) ψ_ref - ψ [rad]; pose_error: (N, 6) X_ref - X [m, rad], true
    (noise-free) values -> (N,) [SI]. J is the sum of these terms over k = 0 … K-1.
    """
    return squared_sum(joint_error) + squared_sum(pose_error)


def sample_joint_sq_deg(joint_error):
    """Eq. 13's term of one sample k before the mean: Σ_i e_i(k)² in degrees.

    joint_error: (N, 6) ψ_ref - ψ [rad] -> (N,) [deg²]; e_MS = Σ_k of these / (6K).
    """
    return squared_sum(joint_error * RAD_TO_DEG)


def sample_saturated(command, tau_max):
    """Whether sample k's command is clipped: |u_j(k)| > τ_max for at least one joint j.

    command: (N, 6) u(k) before the clip [N·m]; tau_max [N·m] (inf: never) -> (N,) bool. The
    saturation of a run is the share of its samples for which this holds.
    """
    return np.any(np.abs(command) > tau_max, axis=-1)


def effort(torque_sq, K: int, torque_ref: float):
    """E = (1/(6K)) Σ_k Σ_j (τ_j(k)/τ_ref)²: the mean squared applied torque, normalised by τ_ref.

    torque_sq: (N, 6) Σ_k τ_j(k)² of the applied (clipped) torque [N²·m²]; K: samples of the run;
    torque_ref: τ_ref [N·m] -> (N,) [1]. E = 1 for a run that applies ±τ_ref on every joint at
    every sample. The joints are summed left to right, so a row's E never depends on the batch.
    """
    total = torque_sq[..., 0]
    for j in range(1, torque_sq.shape[-1]):
        total = total + torque_sq[..., j]
    return total / (6.0 * K * torque_ref * torque_ref)


class LoopSums(NamedTuple):
    """What a closed-loop engine returns for a batch of N individuals over K samples."""

    cost_sum: np.ndarray  # (N,) Σ_k sample_cost, SI units (Eq. 12)
    joint_sq_deg: np.ndarray  # (N,) Σ_k sample_joint_sq_deg [deg²] (Eq. 13 times 6K)
    diverged_at: np.ndarray  # (N,) int: the sample k_div of divergence, K when the loop stayed stable
    torque_peak: np.ndarray  # (N, 6) max_k |τ| [N·m]
    torque_sq: np.ndarray  # (N, 6) Σ_k τ² [N²·m²]
    saturated: np.ndarray  # (N,) int: the samples whose command was clipped (sample_saturated)

    @classmethod
    def start(cls, n: int, K: int) -> LoopSums:
        """The sums of n individuals before the first sample (none diverged: k_div = K), for an engine to fill."""
        return cls(
            cost_sum=np.zeros(n),
            joint_sq_deg=np.zeros(n),
            diverged_at=np.full(n, K, dtype=np.int64),
            torque_peak=np.zeros((n, 6)),
            torque_sq=np.zeros((n, 6)),
            saturated=np.zeros(n, dtype=np.int64),
        )


def divergence_penalty(K: int, diverged_at: np.ndarray) -> np.ndarray:
    """J = K (6π² + 40) (2 - k_div / K): above any stable run's cost, larger the earlier it diverged.

    K: samples of the run; diverged_at: (N,) k_div -> (N,) [SI]. A stable run's cost is below
    K (6π² + 40): each joint error stays within π and each pose error component is bounded by the
    workspace (docs/model.md, "The closed loop and the cost").
    """
    return K * (6.0 * np.pi**2 + 40.0) * (2.0 - np.asarray(diverged_at, dtype=float) / K)


def summarise(sums: LoopSums, K: int, torque_ref: float) -> dict:
    """Cost (N,) Eq. 12 or the penalty, e_ms (N,) Eq. 13 [deg²], diverged (N,) bool, torque_peak
    and torque_rms (N, 6) [N·m], diverged_at (N,), effort (N,) and saturation (N,).

    torque_ref: τ_ref of the effort [N·m]; where it is not finite the effort is undefined and NaN
    for every individual. A diverged individual's e_ms and effort are inf (its run is not over
    the K samples); its torque figures and saturation are over the samples it was simulated.
    """
    diverged = sums.diverged_at < K
    cost = np.where(diverged, divergence_penalty(K, sums.diverged_at), sums.cost_sum)
    e_ms = np.where(diverged, np.inf, sums.joint_sq_deg / (6.0 * K))
    samples = np.maximum(np.minimum(sums.diverged_at, K), 1)
    torque_rms = np.sqrt(sums.torque_sq / samples[:, None])
    if np.isfinite(torque_ref):
        normalised = np.where(diverged, np.inf, effort(sums.torque_sq, K, torque_ref))
    else:
        normalised = np.full(diverged.shape, np.nan)
    return {
        "cost": cost,
        "e_ms": e_ms,
        "diverged": diverged,
        "diverged_at": sums.diverged_at.copy(),
        "torque_peak": sums.torque_peak.copy(),
        "torque_rms": torque_rms,
        "effort": normalised,
        "saturation": sums.saturated / samples,
    }
