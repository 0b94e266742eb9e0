"""`python -m sim`: the four controllers on the default spiral with hand-picked gains, as a table.

A quick look at the plant without the tuning service: each controller runs the design page's
default scenario (2 s spiral, sensor noise σ = 1e-3 rad) with gains that track it stably.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import ENGINES, TRAJECTORIES, Scenario, evaluate

EXAMPLE_GAINS = {
    "pid": {"K_P": 1e5, "K_I": 1e5, "K_D": 1e3},
    "fic": {"S_e": 10.0, "S_d": 0.01, "S_u": 1e4},
    "observer_pd": {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3},
    "model_based": {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3},
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim", description=__doc__.splitlines()[0])
    parser.add_argument("--trajectory", choices=TRAJECTORIES, default="spiral")
    parser.add_argument("--engine", choices=ENGINES, default="compiled")
    parser.add_argument("--noise-std", type=float, default=1e-3, help="sensor noise std [rad]")
    args = parser.parse_args(argv)
    print(f"{args.trajectory}, noise σ = {args.noise_std:g} rad, {args.engine} engine")
    print(f"{'controller':<12} {'J (Eq. 12)':>12} {'e_MS [deg²]':>12} {'peak τ [N·m]':>13} {'RMS τ [N·m]':>12} {'time [s]':>9}")
    for controller, gains in EXAMPLE_GAINS.items():
        scenario = Scenario(controller=controller, trajectory=args.trajectory, noise_std=args.noise_std,
                            engine=args.engine)
        start = time.perf_counter()
        result = evaluate(scenario, {name: np.full(6, value) for name, value in gains.items()})
        elapsed = time.perf_counter() - start
        print(f"{controller:<12} {result.cost[0]:>12.5g} {result.e_ms[0]:>12.4g} {result.torque_peak[0].max():>13.1f}"
              f" {result.torque_rms[0].max():>12.1f} {elapsed:>9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
