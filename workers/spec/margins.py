"""A result's stability margins and gain drift: the spec field that places the frozen poses, and
the records a result, a front point and a re-evaluation carry (docs/api.md, "Margins and drift").

`sim.margins` computes both (docs/model.md): the margins of the loop linearised at quasi-static
poses along the reference, broken at the plant input (the six torque loops), the worst over the
poses; the drift, J and e_MS of the gains on the nonlinear plant with the loop gains scaled by k
and with one more sample of delay. These records are their JSON shapes, numbers non-finite as
null (an infinite classical gain margin: a loop whose phase never crosses -180°).

Pure pydantic, like the rest of the spec room.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from .base import Integer, Number, SpecModel

__all__ = [
    "DEFAULT_POSE_STEP",
    "POSE_STEP_RANGE",
    "DRIFT_RUNS",
    "MarginsSpec",
    "JointMargins",
    "LoopMargins",
    "DriftRun",
    "DriftFactor",
    "DriftDelay",
    "GainDrift",
]

DEFAULT_POSE_STEP = 0.1
"""[s] time between the frozen poses the loop is linearised at, by default."""

POSE_STEP_RANGE = (0.01, 60.0)
"""[s] what `margins.pose_step` may be: below 10 ms the poses of a long path cost more than the job's
end should (the computation grows with their number); above the longest path there is one pose."""

DRIFT_RUNS = 6
"""Runs one gain set's drift simulates (in one engine call, `sim.margins.drift`): the nominal gains and
each of the four loop-gain factors on the scenario, and the nominal gains with one more sample of delay."""


class MarginsSpec(SpecModel):
    """How a job's result margins are computed: pose_step [s], the time between the poses along
    the reference at which the loop is linearised (the first at t = 0). At its default the field
    stays out of the stored and hashed spec, so the specs stored before it keep their hashes."""

    pose_step: Number = Field(DEFAULT_POSE_STEP, ge=POSE_STEP_RANGE[0], le=POSE_STEP_RANGE[1], allow_inf_nan=False)


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class JointMargins(_Record):
    """One joint's loop broken alone (the other five closed) at its worst pose: disk_margin α
    [1], the symmetric disk margin; disk_gain_margin_db [dB] and disk_phase_margin_deg [deg], the
    gain and phase variations it guarantees together; gain_margin_db [dB] and phase_margin_deg
    [deg], the classical margins (null: none, e.g. a phase that never crosses -180°)."""

    joint: Integer
    disk_margin: float | None
    disk_gain_margin_db: float | None
    disk_phase_margin_deg: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None


class LoopMargins(_Record):
    """A gain set's margins, the worst over the poses (null for an unstable linearised loop, where
    a margin means nothing).

    disk_margin [1], disk_gain_margin_db [dB], disk_phase_margin_deg [deg]: the smallest
    loop-at-a-time disk margin over the joints and poses, and the gain and phase variations it
    guarantees; worst_time [s]: the time of the pose it is at; per_joint: each joint's margins
    (`JointMargins`); multiloop_disk_margin [1]: a lower bound of the disk margin with all six
    loops varied at once (μ upper bound); gain_factor_range [k_min, k_max] [1]: the common factor
    on the loop gains over which the linearised loop stays stable (null ends: unbounded);
    delay_margin_samples: the extra samples of measurement delay it tolerates;
    spectral_radius_max [1]: the closed loop's largest spectral radius over the poses (stable
    iff below 1); stable: below 1 at every pose; method: how it was computed.
    """

    disk_margin: float | None
    disk_gain_margin_db: float | None
    disk_phase_margin_deg: float | None
    worst_time: float | None
    per_joint: list[JointMargins] | None
    multiloop_disk_margin: float | None
    gain_factor_range: list[float | None] | None
    delay_margin_samples: int | None
    spectral_radius_max: float | None
    stable: bool
    method: str


class DriftRun(_Record):
    """The gains simulated on the job's own (nominal) scenario, nonlinear plant: J (Eq. 12) [SI];
    e_ms (Eq. 13) [deg²], null if it diverged; diverged."""

    J: float
    e_ms: float | None
    diverged: bool


class DriftFactor(DriftRun):
    """The run with the loop gains multiplied by k [1]."""

    k: float


class DriftDelay(DriftRun):
    """The run with `samples` more samples of measurement delay."""

    samples: int


class GainDrift(_Record):
    """What a drift of the gains or of the delay does on the nonlinear plant: factors, one run per
    loop-gain factor k; extra_delay, the run with one more sample of delay; nominal, the gains as
    they are (the result's J on its nominal scenario)."""

    factors: list[DriftFactor]
    extra_delay: DriftDelay
    nominal: DriftRun
