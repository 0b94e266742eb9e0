"""sim.engines.warm: the margin bound's kernels are made ready with the argument types a job's bound
gives them, so that the job's calls reuse those builds instead of compiling others."""

import re
import subprocess
import sys

import numpy as np

import sim
from sim.engines import warm
from sim.margins.population import PopulationMargins
from tests.helpers.plant import STABLE


def test_the_margin_kernels_are_built_for_the_types_a_bound_gives_them():
    load = warm.load_margin_kernels()
    kernels = warm._margin_kernels()
    built = [tuple(kernel.signatures) for kernel in kernels]
    assert all(len(signatures) == 1 for signatures in built), built
    assert load.seconds >= 0.0 and load.cache_path.name.startswith("margins")
    rng = np.random.default_rng(4)
    base = np.array(list(STABLE["model_based"].values()))
    sets = np.broadcast_to(base[None, :, None] * 10.0 ** rng.uniform(-0.5, 0.5, (8, base.size, 1)), (8, base.size, 6))
    for robot in (sim.Robot(), sim.Robot(coulomb=30.0)):  # undamped: the modes; damped: the push-through form
        scenario = sim.Scenario(controller="model_based", duration=0.4, robot=robot, delay_samples=1)
        PopulationMargins(scenario).bound(sets.copy(), 0.0)
    assert [tuple(kernel.signatures) for kernel in kernels] == built


def test_the_warm_command_makes_both_ready_and_says_how():
    # the margin bound's kernels are made ready in a spawned process beside the simulation kernel
    done = subprocess.run(
        [sys.executable, "-m", "sim.engines.warm"], capture_output=True, text=True, timeout=600, check=True
    )
    lines = done.stdout.splitlines()
    assert re.fullmatch(r"(compiled|loaded) the simulation kernel .*", lines[-2]), done.stdout
    assert re.fullmatch(r"(compiled|loaded) the margin bound's kernels in \d+\.\d s; cached in .*", lines[-1]), (
        done.stdout
    )
