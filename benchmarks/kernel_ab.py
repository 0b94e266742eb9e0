"""Two versions of the compiled kernel side by side in one process: their speed and whether each
lane's results are the same bits. Asserts nothing.

A version is the kernel of a git revision (`--base REV`, default HEAD), this checkout's
`_kernel.py` (`worktree`, the default `--candidate`), or experiments on it, comma-separated
(`benchmarks/kernel_variants.py`): `lanes=N` (blocks of N lanes), `interleave=G` (the stage
passes' lane loops split into G groups side by side), `vector-trig` (libm's sin and cos replaced
by a vectorisable polynomial: a bound, its last bits differ).
Each version runs through `sim.engines.compiled.run_lanes` (the module's kernel swapped for the
call), on the default scenario (model_based, 2 s spiral): N = 100 lanes on one scenario and
8 × 100 lanes on the eight scenarios of `benchmarks/plant.py`, stable gains (timed) and the GA
draw (compared too: some lanes diverge). `ROUNDS` rounds alternate the two versions; the median
and best wall and CPU times of each, and the ratio of the medians, are printed, with the load
average. A version's source is written once to `NUMBA_CACHE_DIR/kernel_ab/` under its hash, so
numba compiles it once (about a minute) and loads it afterwards.

Run: `python benchmarks/kernel_ab.py [--base REV] [--candidate worktree|REV|lanes=N,interleave=G,
vector-trig] [--threads 1 2]` from the repository root.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import importlib.util
import os
import subprocess
import sys
import time
import types
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import kernel_variants  # noqa: E402
from plant import STABLE, ga_draw, robust_scenarios  # noqa: E402

import sim  # noqa: E402
from sim.engines import cache, compiled  # noqa: E402
from sim.scenario import check_gains  # noqa: E402

ROUNDS = 7
KERNEL_PATH = "sim/engines/compiled/_kernel.py"


def revision_text(revision: str) -> str:
    """The kernel's source at git revision `revision`."""
    return subprocess.run(
        ["git", "show", f"{revision}:{KERNEL_PATH}"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


def version_text(name: str, on: str = "worktree") -> str:
    """The source of version `name`: `worktree`, a git revision, or a comma-separated list of
    experiments applied in order to the kernel `on` (`worktree` or a revision; `lanes=N` writes it
    anew with this checkout's generator; `interleave=G`, `vector-trig`: `benchmarks/kernel_variants.py`)."""
    experiments = [part for part in name.split(",") if part.split("=")[0] in ("lanes", "interleave", "vector-trig")]
    if name != "worktree" and not experiments:
        return revision_text(name)
    text = (ROOT / KERNEL_PATH).read_text() if on == "worktree" else revision_text(on)
    for part in experiments:
        key, _, value = part.partition("=")
        if key == "lanes":
            text = kernel_variants.lanes_text(int(value))
        elif key == "interleave":
            text = kernel_variants.interleave_text(text, int(value))
        else:
            text = kernel_variants.vector_trig_text(text)
    return text


def load(text: str):
    """The kernel module of source `text`, from a file named by its hash (numba's cache keys on it)."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(os.environ.get(cache.CACHE_VARIABLE) or cache.default_cache_dir()) / "kernel_ab"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"kernel_{digest}.py"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    spec = importlib.util.spec_from_file_location(f"kernel_{digest}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # numba's cached build imports its module by name when it loads
    spec.loader.exec_module(module)
    return module


def _one_task_per_block(kernel):
    """A kernel from before the narrow blocks (no `NARROW_LANES`), called as today's: its `run_blocks`
    takes no schedule and runs one task per block of LANES lanes."""
    shim = types.SimpleNamespace(**{name: getattr(kernel, name) for name in dir(kernel) if not name.startswith("__")})
    shim.run_blocks = lambda *arguments: kernel.run_blocks(*arguments[:-2])  # the schedule's blocks, first
    return shim


@contextlib.contextmanager
def using(kernel):
    """`sim.engines.compiled.run_lanes` running `kernel` (a module of `_kernel`'s layout) meanwhile."""
    saved = compiled._kernel, compiled._CODES
    compiled._kernel = kernel if hasattr(kernel, "NARROW_LANES") else _one_task_per_block(kernel)
    compiled._CODES = {key: code for code, key in enumerate(kernel.CONTROLLER_KEYS)}
    try:
        yield
    finally:
        compiled._kernel, compiled._CODES = saved


def cases():
    """{label: (prepared, lane_scenario, gains)} of the comparison."""
    spiral = sim.Scenario(controller="model_based", trajectory="spiral", engine="compiled")
    eight = [s.prepared for s in robust_scenarios(spiral)]
    out = {}
    for lanes, prepared, lane_scenario in (
        (100, [spiral.prepared], np.zeros(100, dtype=np.int64)),
        (800, eight, np.repeat(np.arange(8, dtype=np.int64), 100)),
    ):
        stable = {name: np.full((lanes, 6), value) for name, value in STABLE.items()}
        draw = {name: np.tile(values, (lanes // 100, 1)) for name, values in ga_draw(100).items()}
        out[(lanes, "stable")] = (prepared, lane_scenario, check_gains("model_based", stable))
        out[(lanes, "GA draw")] = (prepared, lane_scenario, check_gains("model_based", draw))
    return out


def run(kernel, case):
    prepared, lane_scenario, gains = case
    with using(kernel):
        wall, cpu = time.perf_counter(), time.process_time()
        sums, _ = compiled.run_lanes(prepared, "model_based", gains, lane_scenario)
        return time.perf_counter() - wall, time.process_time() - cpu, sums


def difference(a, b) -> str:
    """'bit for bit', or the largest relative difference of the sums' float fields and the integer ones that moved."""
    if all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True)):
        return "bit for bit"
    worst, moved = 0.0, []
    for name, x, y in zip(a._fields, a, b, strict=True):
        if x.dtype.kind == "i":
            if not np.array_equal(x, y):
                moved.append(f"{name} in {int(np.sum(x != y))} lanes")
        else:
            scale = np.maximum(np.abs(x), np.abs(y))
            with np.errstate(invalid="ignore", divide="ignore"):
                worst = max(worst, float(np.nanmax(np.where(scale > 0, np.abs(x - y) / scale, 0.0))))
    return f"max relative difference {worst:.2e}" + (f"; {', '.join(moved)} moved" if moved else "")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="HEAD", help="git revision of the base kernel (default HEAD)")
    parser.add_argument(
        "--candidate",
        default="worktree",
        help="worktree, a git revision, or experiments: lanes=N,interleave=G,vector-trig",
    )
    parser.add_argument("--on", default="worktree", help="the kernel the experiments change: worktree or a revision")
    parser.add_argument("--threads", type=int, nargs="+", default=[2])
    parser.add_argument("--rounds", type=int, default=ROUNDS)
    args = parser.parse_args(argv)
    versions = {}
    for label, name in (("base", args.base), ("candidate", args.candidate)):
        start = time.perf_counter()
        module = load(version_text(name, args.on))
        with using(module):
            compiled.warm_up()
        versions[label] = module
        print(f"{label}: {name}, LANES = {module.LANES}, ready in {time.perf_counter() - start:.1f} s")
    all_cases = cases()
    print()
    print("each lane's sums, candidate against base:")
    for key, case in all_cases.items():
        base, candidate = run(versions["base"], case)[2], run(versions["candidate"], case)[2]
        print(f"  {key[0]} lanes, {key[1]}: {difference(base, candidate)}")
    print()
    print(f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(
        "{:>6} {:>7} {:<10} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9}".format(
            "lanes", "threads", "version", "median [s]", "best [s]", "CPU med.", "CPU best", "speed-up", "CPU s-up"
        )
    )
    for threads in args.threads:
        numba.set_num_threads(threads)
        for lanes in (100, 800):
            case = all_cases[(lanes, "stable")]
            times = {label: [] for label in versions}
            for _ in range(args.rounds):
                for label, module in versions.items():
                    wall, cpu, _ = run(module, case)
                    times[label].append((wall, cpu))
            medians = {label: np.median(np.array(t), axis=0) for label, t in times.items()}
            for label, t in times.items():
                t = np.array(t)
                speed = medians["base"] / medians[label]
                print(
                    f"{lanes:>6} {threads:>7} {label:<10} {medians[label][0]:>11.4f} {t[:, 0].min():>11.4f}"
                    f" {medians[label][1]:>11.4f} {t[:, 1].min():>11.4f} {speed[0]:>9.2f} {speed[1]:>9.2f}"
                )
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
