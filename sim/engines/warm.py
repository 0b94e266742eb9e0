"""The compiled kernel made ready before it is needed: compiled, or loaded from its cache, and which.

A worker calls `load_kernel` before it claims its first job, so that no job waits for the compiler
and the worker's log says when it compiled (`workers.runtime.process`); `python -m sim.engines.warm`
does the same and prints the line (the quickstart, CI and the Docker image run it). It also makes the
margin bound's kernels ready (`load_margin_kernels`: `sim.margins.bound_kernels`,
`sim.margins.bound_stability`, and the margins' eigenvalues, `sim.margins.eigen`), so that a job
with a margin constraint finds them in the cache rather than compiling them (half a minute) inside
its first generation. Importing this module
loads numba and the kernel's module (not the compiled kernel itself, nor the margins' modules).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import NamedTuple

# numba's one CPU target, whose contexts every jitted function shares (numba loaded before
# `compiled` sets its cache's place reads the place anew: `sim.engines.cache`)
from numba.core.registry import cpu_target

from . import compiled
from .compiled import _kernel

__all__ = ["KernelLoad", "cached_build_exists", "prepare_loader", "load_kernel", "load_margin_kernels", "describe"]


class KernelLoad(NamedTuple):
    """How the kernel became ready: `compiled` (True: numba compiled it, the cache held no build for
    this source and these versions; False: loaded from the cache), in `seconds` [s], cached in
    `cache_path` (a folder of the cache directory, for the kernel's source file)."""

    compiled: bool
    seconds: float
    cache_path: Path


def cached_build_exists() -> tuple[bool, Path]:
    """(whether the cache holds an index of the kernel's entry point, the kernel's cache folder),
    before the kernel is loaded. An index may still be stale (another numba version, an edited
    kernel): only `load_kernel` knows for sure."""
    path = Path(_kernel.run_blocks.stats.cache_path)
    module = _kernel.__name__.rpartition(".")[2]
    return any(path.glob(f"{module}.run_blocks-*.nbi")), path


def prepare_loader() -> None:
    """Build numba's typing and target contexts (its registries of numpy's functions and types), the
    bulk of a cached kernel's load, without loading the kernel.

    For a process that forks the workers (a fork server): the kernel's parallel loop runs on GNU
    OpenMP, whose threads do not survive a fork, and they start when the kernel is loaded; the
    contexts hold none. Each forked process then loads the kernel itself, in a few hundredths of a second.
    """
    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()


def load_kernel() -> KernelLoad:
    """Compile the kernel or load it from the cache (`sim.engines.compiled.warm_up`), and say which."""
    start = time.perf_counter()
    compiled.warm_up()
    stats = _kernel.run_blocks.stats
    return KernelLoad(
        compiled=sum(stats.cache_misses.values()) > 0,
        seconds=time.perf_counter() - start,
        cache_path=Path(stats.cache_path),
    )


def _margin_kernels() -> list:
    from sim.margins import bound_kernels, bound_stability, eigen

    return [
        eigen._dgeev,  # the reported margins' eigenvalues (`sim.margins.stability`), and the bound's
        bound_kernels.loop_factors,
        bound_kernels.grid_extremes,
        bound_kernels.point_alphas,
        bound_kernels.undamped_alphas,
        bound_stability._certificates,  # and the Schur form it calls (`sim.margins.schur`), compiled into it
    ]


def load_margin_kernels() -> KernelLoad:
    """Compile the margin bound's kernels or load them from the cache, and say which (`compiled`: any of
    them compiled; `cache_path`: their cache folder).

    One small bound (`sim.margins.population.PopulationMargins.bound`, threshold 0, so that every stage
    runs) on an undamped plant (its refinement in the plant's modes) and on a damped one (the
    push-through form): the kernels get the argument types a job gives them, so the job's calls
    find these builds instead of compiling others."""
    import numpy as np

    from sim import Robot, Scenario
    from sim.controllers.registry import controller as declaration
    from sim.margins.eigen import eigenvalues
    from sim.margins.population import PopulationMargins

    start = time.perf_counter()
    eigenvalues(np.eye(3))
    box = declaration("model_based").boxes[""]
    gains = np.array([10.0 ** (0.5 * (low + high)) for low, high in box.values()])
    sets = np.broadcast_to(gains[None, :, None], (2, gains.size, 6))
    for robot in (Robot(), Robot(b=20.0)):
        scenario = Scenario(controller="model_based", duration=0.2, noise_std=0.0, robot=robot)
        PopulationMargins(scenario, pose_step=0.1).bound(sets, 0.0)
    kernels = _margin_kernels()
    return KernelLoad(
        compiled=any(sum(kernel.stats.cache_misses.values()) > 0 for kernel in kernels),
        seconds=time.perf_counter() - start,
        cache_path=Path(kernels[0].stats.cache_path),
    )


def describe(load: KernelLoad) -> str:
    """`compiled the simulation kernel in 61.8 s; cached in DIR` or `loaded the simulation kernel from DIR in 0.4 s`."""
    if load.compiled:
        return f"compiled the simulation kernel in {load.seconds:.1f} s; cached in {load.cache_path}"
    return f"loaded the simulation kernel from {load.cache_path} in {load.seconds:.1f} s"


def main() -> None:
    """Make the simulation kernel and the margin bound's kernels ready, and print how each became so.

    numba compiles on one thread of its process, so the margin bound's kernels compile in a process
    of their own (spawned: none of this one's numba state copied), beside the simulation kernel:
    a cold cache is ready in the longer of the two compiles instead of their sum."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    cached, path = cached_build_exists()
    if not cached:
        print(f"compiling the simulation kernel (once: about a minute) into {path}", flush=True)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as beside:
        pending = beside.submit(load_margin_kernels)
        print(describe(load_kernel()), flush=True)
        margins = pending.result()
    verb = "compiled" if margins.compiled else "loaded"
    print(f"{verb} the margin bound's kernels in {margins.seconds:.1f} s; cached in {margins.cache_path}")


if __name__ == "__main__":
    main()
