"""Throughput of the closed-loop engines on the GA's workload: prints a table, asserts nothing.

Workload: the default spiral (2 s at 1 kHz, RK4, σ = 1e-3 rad sensor noise) with the model-based
controller (gravity feedforward). Two gain sets per N:
- `GA draw`: log-uniform draws from the default model_based box (log10 K_P [4.5, 5.8],
  K_D [2, 3.5], L_P [5, 6.5], L_D [2.5, 3.45]) with a fixed seed: some individuals diverge and
  stop early, as in a real first generation;
- `stable`: every individual K_P = 1e5, K_D = 1e3, L_P = 3e5, L_D = 1e3 (none diverges).
Individual-steps are counted nominally, N × K, whether or not an individual diverged.

Scenarios side by side: the population of 100 (`GA draw`) on the spiral alone (`sim.evaluate`) and on
8 scenarios at once (`sim.evaluate_scenarios`, 800 closed loops in one kernel call): noise seeds 0-7,
each with one of payload scale 1 or 1.2 (platform mass and inertia; the feedforward's model stays
nominal) and friction b = 0 or 20 N·m·s/rad. The 8-scenario call should take at most 8.5 times
the single one.

The actuator and sensor effects (docs/model.md, "The actuator and the sensor"), each on its own, on one
thread with the `stable` population of 100: their cost over the ideal plant, in CPU time.

The numpy engine simulates shorter heads of the same spiral (see the `duration` column) to keep
the run short; its rate per sample does not depend on the duration. It runs on one thread, so
the thread count does not apply to it.

Run: `python benchmarks/plant.py` from the repository root (about a minute and a half).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
from sim.scenario import check_gains  # noqa: E402

SIZES = (1, 10, 100, 1000)
NUMPY_DURATION = {1: 0.5, 10: 0.5, 100: 0.5, 1000: 0.1}  # [s] heads of the spiral for the slow engine
GA_BOUNDS = {"K_P": (4.5, 5.8), "K_D": (2.0, 3.5), "L_P": (5.0, 6.5), "L_D": (2.5, 3.45)}
STABLE = {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}
SEED = 2026
ROUNDS = 3
PAYLOAD_SCALES = (1.0, 1.2)
FRICTIONS = (0.0, 20.0)  # [N·m·s/rad]


def ga_draw(n: int) -> dict:
    """(n, 6) gains per name, log-uniform in the default box, one value per individual for all joints."""
    rng = np.random.default_rng(SEED)
    return {name: np.repeat(10.0 ** rng.uniform(lo, hi, (n, 1)), 6, axis=1) for name, (lo, hi) in GA_BOUNDS.items()}


def stable(n: int) -> dict:
    return {name: np.full((n, 6), value) for name, value in STABLE.items()}


def best_time(scenario: sim.Scenario, gains: dict, repeats: int) -> tuple[float, sim.Result]:
    best, result = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = sim.evaluate(scenario, gains)
        best = min(best, time.perf_counter() - start)
    return best, result


def robust_scenarios(base: sim.Scenario) -> list[sim.Scenario]:
    """8 variations of `base`: noise seeds 0-7, each with one payload scale and one friction."""
    nominal = base.robot
    scenarios = []
    for seed in range(8):
        scale = PAYLOAD_SCALES[seed % 2]
        plant = nominal.replace(
            m_p=scale * nominal.m_p, platform_inertia=scale * nominal.platform_inertia, b=FRICTIONS[seed // 2 % 2]
        )
        scenarios.append(base.replace(seed=seed, robot=plant, model_robot=nominal))
    return scenarios


def _timed(call) -> tuple[float, float]:
    """(wall, CPU time of the process's threads) of call() [s]."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def side_by_side(spiral: sim.Scenario, threads_available: int) -> None:
    """One scenario against eight, interleaved in ROUNDS rounds of two calls each, the best of each kept.

    Beside the wall times (the target's measure), the CPU times: on a machine shared with other work a
    long call meets more of the neighbours' bursts than a short one, which the CPU time does not count.
    """
    scenarios = robust_scenarios(spiral)
    gains = check_gains("model_based", ga_draw(100))
    # untimed: makes each scenario's paths and noise once (cached on the scenario, as in a tuning job)
    results = sim.evaluate_scenarios(scenarios, gains)
    K = spiral.prepared.t.shape[0]
    print("one GA generation (N = 100, GA draw) on 1 scenario and on 8 at once (the whole 2 s spiral):")
    header = ("threads", "1 scen. [s]", "8 scen. [s]", "ratio", "CPU ratio", "lane-steps/s (8)")
    print("{:>7} {:>12} {:>12} {:>7} {:>10} {:>19}".format(*header))
    for threads in sorted({1, min(2, threads_available)}):
        numba.set_num_threads(threads)
        one = eight = (np.inf, np.inf)
        for _ in range(2 * ROUNDS):
            one = np.minimum(one, _timed(lambda: sim.evaluate(spiral, gains)))
            eight = np.minimum(eight, _timed(lambda: sim.evaluate_scenarios(scenarios, gains)))
        rate = len(scenarios) * 100 * K / eight[0]
        print(
            f"{threads:>7} {one[0]:>12.4f} {eight[0]:>12.4f} {eight[0] / one[0]:>7.2f} {eight[1] / one[1]:>10.2f}"
            f" {rate:>19,.0f}"
        )
    numba.set_num_threads(threads_available)
    diverged = ", ".join(str(int(result.diverged.sum())) for result in results)
    print(f"diverged per scenario: {diverged} (target: ratio at most 8.5)")
    print()


EFFECTS = {
    "encoder (r = 2π/4096)": {"encoder_resolution": 2.0 * np.pi / 4096},
    "delay (d = 2 samples)": {"delay_samples": 2},
    "lag (T = 3 ms)": {"robot": {"actuator_time_constant": 3e-3}},
    "Coulomb (150 N·m)": {"robot": {"coulomb": 150.0}},
}


def effects(spiral: sim.Scenario, threads_available: int) -> None:
    """The ideal plant against each effect alone, interleaved in ROUNDS rounds, the best CPU time kept."""
    gains = check_gains("model_based", stable(100))
    scenarios = {"none (the ideal plant)": spiral}
    for label, keywords in EFFECTS.items():
        keywords = dict(keywords)
        if "robot" in keywords:
            keywords["robot"] = spiral.robot.replace(**keywords["robot"])
        scenarios[label] = spiral.replace(**keywords)
    numba.set_num_threads(1)
    best = dict.fromkeys(scenarios, np.inf)
    for _ in range(2 * ROUNDS):
        for label, scenario in scenarios.items():
            best[label] = min(best[label], _timed(lambda scenario=scenario: sim.evaluate(scenario, gains))[1])
    numba.set_num_threads(threads_available)
    print("one GA generation (N = 100, stable, the whole 2 s spiral, 1 thread) with each actuator or sensor effect:")
    print("{:<24} {:>9} {:>7}".format("effect", "CPU [s]", "ratio"))
    for label, cpu in best.items():
        print(f"{label:<24} {cpu:>9.4f} {cpu / best['none (the ideal plant)']:>7.2f}")
    print()


def main() -> None:
    spiral = sim.Scenario(controller="model_based", trajectory="spiral", engine="compiled")
    K = spiral.prepared.t.shape[0]
    threads_available = numba.config.NUMBA_NUM_THREADS
    start = time.perf_counter()
    sim.evaluate(spiral.replace(duration=0.01), stable(1))
    first_call = time.perf_counter() - start
    print(
        f"spiral {K * spiral.sample_time:g} s at {1 / spiral.sample_time:g} Hz, RK4, model_based (gravity), "
        f"noise σ = {spiral.noise_std:g} rad; numba {numba.__version__}, {threads_available} threads available, "
        f"threading layer {numba.threading_layer()}"
    )
    print(f"compiled engine, first call in this process (compile or load from the numba cache): {first_call:.2f} s")
    print()
    side_by_side(spiral, threads_available)
    effects(spiral, threads_available)

    # The compiled rows are timed in ROUNDS interleaved sweeps and the best of each is kept: on a
    # shared machine a neighbour's burst then spoils one sweep, not a whole row.
    configurations = [
        (label, make, threads, n)
        for label, make in (("GA draw", ga_draw), ("stable", stable))
        for threads in sorted({1, min(2, threads_available)})
        for n in SIZES
    ]
    best = {}
    for _ in range(ROUNDS):
        for label, make, threads, n in configurations:
            numba.set_num_threads(threads)
            wall, result = best_time(spiral, check_gains("model_based", make(n)), 3 if n <= 100 else 1)
            key = (label, threads, n)
            best[key] = (min(wall, best.get(key, (np.inf,))[0]), int(result.diverged.sum()))
    numba.set_num_threads(threads_available)

    rows, generation = [], {}
    duration = K * spiral.sample_time
    for label, _, threads, n in configurations:
        wall, diverged = best[(label, threads, n)]
        rows.append(("compiled", threads, label, n, duration, wall, n * K / wall, diverged))
        if n == 100:
            generation[("compiled", threads, label)] = wall
    for label, make in (("GA draw", ga_draw), ("stable", stable)):
        for n in SIZES:
            head = NUMPY_DURATION[n]
            scenario = spiral.replace(engine="numpy", duration=head)
            k = round(head / spiral.sample_time)
            wall, result = best_time(scenario, check_gains("model_based", make(n)), 1)
            rows.append(("numpy", "-", label, n, head, wall, n * k / wall, int(result.diverged.sum())))
            if n == 100:
                generation[("numpy", "-", label)] = wall * K / k

    header = ("engine", "threads", "gains", "N", "duration [s]", "wall [s]", "individual-steps/s", "diverged")
    print("{:<9} {:>7} {:<8} {:>5} {:>12} {:>9} {:>19} {:>8}".format(*header))
    for engine, threads, label, n, duration, wall, rate, diverged in rows:
        print(f"{engine:<9} {threads!s:>7} {label:<8} {n:>5} {duration:>12g} {wall:>9.4f} {rate:>19,.0f} {diverged:>8}")
    print(
        "numpy rows: shorter heads of the same spiral (the duration column; its rate per sample does not depend on"
        " it, but fewer individuals diverge within a short head); the numpy engine runs on one thread, so the"
        " thread count does not apply to it."
    )
    print()

    print("one GA generation (N = 100, the whole 2 s spiral):")
    for (engine, threads, label), wall in generation.items():
        note = " (extrapolated from the shorter head)" if engine == "numpy" else ""
        print(f"  {engine:<9} threads {threads!s:>2}  {label:<8} {wall:8.3f} s{note}")
    print()

    rate = {(engine, threads, label, n): r for engine, threads, label, n, _, _, r, _ in rows}
    for label in ("GA draw", "stable"):
        speedup = rate[("numpy", "-", label, 100)] / rate[("numpy", "-", label, 1)]
        print(f"numpy engine, speed-up per individual at N = 100 over N = 1 ({label}): {speedup:.1f}x (target: 40x)")
    two = min(2, threads_available)
    print(
        f"compiled engine, N = 100, {two} threads (stable): {rate[('compiled', two, 'stable', 100)]:,.0f} "
        "individual-steps/s (target: 1,000,000)"
    )


if __name__ == "__main__":
    main()
