"""Which blocks of lanes the kernel runs, and which thread runs each: the threads' shares made even.

The kernel runs a block of `LANES` lanes in one pass of vector code, whatever number of its lanes are
real, so a call's time is that of the thread with the most blocks. The default job's generations are
100 or 104 lanes: 13 blocks of 8, seven on one core and six on the other, which waits for a block's
time. A block of `NARROW_LANES` lanes costs less than a full one (`NARROW_COST` of it: its vector
passes take as long, its per-lane scalar parts half), so the lanes past the last full block run in
narrow blocks, and where the full blocks do not share out evenly one of them is split into two
narrow ones on different threads: 104 lanes run as 12 full blocks and 2 narrow ones, 6 + 1 on each
core. Blocks are laid out in lane order (the full ones first, at multiples of `LANES`, as an
individual's neighbouring lanes share them) and handed to threads longest first, each to the thread
with the least work so far.

A lane's results do not depend on the block it runs in, its width or its thread (the passes are the
same operations on each lane), so the schedule changes only the time a call takes.
"""

from __future__ import annotations

import numpy as np

from ._kernel import LANES, NARROW_LANES

__all__ = ["NARROW_COST", "schedule"]

NARROW_COST = 0.73
"""A narrow block's time against a full one's: 4.0 ms against 5.5 ms for the default job's lanes on
the spiral, measured on a Zen 5 core (`benchmarks/kernel_schedule.py` prints it; 0.68–0.73 there)."""


def _makespan(widths: list[int], threads: int) -> tuple[float, list[int]]:
    """(the most work of any thread, the thread of each block) for blocks of `widths`, longest first,
    each to the thread with the least work so far (the lowest-numbered on a tie)."""
    load = [0.0] * threads
    owner = [0] * len(widths)
    for i in sorted(range(len(widths)), key=lambda i: -widths[i]):
        thread = min(range(threads), key=load.__getitem__)
        load[thread] += 1.0 if widths[i] == LANES else NARROW_COST
        owner[i] = thread
    return max(load), owner


def schedule(lanes: int, threads: int) -> tuple[np.ndarray, np.ndarray]:
    """The blocks of `lanes` lanes for `threads` threads: (blocks (B, 2) int64, each block's first lane
    and width; first (threads + 1,) int64, thread t's blocks at rows first[t]…first[t + 1] - 1).

    Of the layouts with up to threads - 1 full blocks split in two and the lanes past the last full
    block in one full or one or two narrow blocks, the one whose busiest thread has the least work;
    on a tie, the one with fewer blocks."""
    if lanes < 0 or threads < 1:
        raise ValueError(f"a schedule needs lanes ≥ 0 and threads ≥ 1, got {lanes} and {threads}")
    full, rest = divmod(lanes, LANES)
    if rest == 0:
        tails = [[]]
    elif rest <= NARROW_LANES:
        tails = [[NARROW_LANES]]
    else:
        tails = [[LANES], [NARROW_LANES, NARROW_LANES]]
    best = None
    for split in range(min(full, threads - 1) + 1):
        for tail in tails:
            widths = [LANES] * (full - split) + [NARROW_LANES] * (2 * split) + tail
            span, owner = _makespan(widths, threads)
            key = (span, len(widths))
            if best is None or key < best[0]:
                best = (key, widths, owner)
    _, widths, owner = best
    starts = np.concatenate([[0], np.cumsum(widths)[:-1]]).astype(np.int64) if widths else np.zeros(0, np.int64)
    order = sorted(range(len(widths)), key=lambda i: (owner[i], starts[i]))
    blocks = np.array([[starts[i], widths[i]] for i in order], dtype=np.int64).reshape(-1, 2)
    counts = np.bincount(np.asarray(owner, dtype=np.int64), minlength=threads)
    first = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return blocks, first
