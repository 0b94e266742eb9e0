"""`loop_margins`' JSON and its refusals, and docs/model.md's account of the method."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import sim
from sim.margins import METHOD, loop_margins
from sim.margins.drift import FACTORS
from sim.margins.frequency import GRID_POINTS, LOCI_FROM, OMEGA_LOW
from sim.margins.stability import LOCI_SLACK
from tests.helpers.plant import STABLE

MODEL = Path(__file__).resolve().parents[3] / "docs" / "model.md"


def test_a_stable_and_an_unstable_gain_set_in_one_call():
    gains = np.array([list(STABLE["model_based"].values()), [1e5, 1e3, 3e5, 1e5]])  # L_D = 1e5: the observer diverges
    stable, unstable = loop_margins(None, sim.Scenario(), "model_based", gains)
    json.dumps([stable, unstable], allow_nan=False)
    assert stable["stable"] and stable["spectral_radius_max"] < 1.0
    assert len(stable["per_joint"]) == 6 and [row["joint"] for row in stable["per_joint"]] == list(range(6))
    assert stable["multiloop_disk_margin"] <= stable["disk_margin"] + 1e-12
    k_min, k_max = stable["gain_factor_range"]
    assert k_min < 1.0 < k_max
    assert stable["method"] == METHOD
    assert not unstable["stable"] and unstable["spectral_radius_max"] >= 1.0
    assert unstable["disk_margin"] is None and unstable["per_joint"] is None
    assert unstable["worst_time"] in [0.1 * i for i in range(20)] or unstable["worst_time"] >= 0.0


def test_the_worst_joint_is_the_reported_margin():
    (out,) = loop_margins(None, sim.Scenario(), "pid", np.array(list(STABLE["pid"].values())))
    assert out["disk_margin"] == min(row["disk_margin"] for row in out["per_joint"])


@pytest.mark.parametrize(
    ("gains", "field"),
    [(np.array([1.0, 2.0]), "gains"), (np.array([1e5, -1.0, 1e3]), "gains"), ({"K_P": 1.0}, "gains.K_I")],
)
def test_bad_gains_are_refused_naming_the_field(gains, field):
    with pytest.raises(sim.InvalidParameter) as error:
        loop_margins(None, sim.Scenario(controller="pid"), "pid", gains)
    assert error.value.field == field


def test_docs_state_the_grid_and_the_method():
    text = MODEL.read_text()
    assert f"a grid of {GRID_POINTS} frequencies log-spaced from {OMEGA_LOW:g} rad/s to π/T_s" in text
    assert f'(`method` "{METHOD}")' in text
    flat = " ".join(text.split())
    assert f"estimate min PM/ω_c is at least {LOCI_FROM} samples" in flat
    assert LOCI_SLACK == 1e-6 and "τ is within 1e-6 of m" in flat
    assert len(FACTORS) + 2 == 6 and "in one engine call of six loops" in flat
