"""`python -m sim`: the controllers on the default spiral with hand-picked gains, as a table.

A quick look at the plant without the tuning service: each controller runs the default scenario
(2 s spiral, sensor noise σ = 1e-3 rad; docs/model.md) with gains that track it stably.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import ENGINES, TRAJECTORIES, Scenario, evaluate

EXAMPLE_GAINS = {
    "pid": {"K_P": 1e5, "K_I": 1e5, "K_D": 3e2},
    "fic": {"S_e": 10.0, "S_d": 0.01, "S_u": 1e4},
    "observer_pd": {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3},
    "model_based": {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3},
    "computed_torque": {"K_P": 600.0, "K_D": 25.0, "L_P": 4.8e5, "L_D": 1.2e3},
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim", description=__doc__.splitlines()[0])
    parser.add_argument("--trajectory", choices=TRAJECTORIES, default="spiral")
    parser.add_argument("--engine", choices=ENGINES, default="compiled")
    parser.add_argument("--noise-std", type=float, default=1e-3, help="sensor noise std [rad]")
    args = parser.parse_args(argv)
    print(f"{args.trajectory}, noise σ = {args.noise_std:g} rad, {args.engine} engine")
    header = (
        "controller",
        "J (Eq. 12)",
        "e_MS [deg²]",
        "peak τ [N·m]",
        "RMS τ [N·m]",
        "effort E",
        "saturation",
        "time [s]",
    )
    print(f"{header[0]:<16}" + "".join(f" {name:>13}" for name in header[1:]))
    for controller, gains in EXAMPLE_GAINS.items():
        scenario = Scenario(
            controller=controller, trajectory=args.trajectory, noise_std=args.noise_std, engine=args.engine
        )
        start = time.perf_counter()
        result = evaluate(scenario, {name: np.full(6, value) for name, value in gains.items()})
        elapsed = time.perf_counter() - start
        figures = (
            f"{result.cost[0]:.5g}",
            f"{result.e_ms[0]:.4g}",
            f"{result.torque_peak[0].max():.1f}",
            f"{result.torque_rms[0].max():.1f}",
            f"{result.effort[0]:.4g}",
            f"{result.saturation[0]:.3f}",
            f"{elapsed:.2f}",
        )
        print(f"{controller:<16}" + "".join(f" {figure:>13}" for figure in figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
