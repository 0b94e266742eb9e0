"""How the result's margins use the two cores: `sim.margins.loop_margins` of the default job's result with
the factor range beside the frequency sweep or after it, and the eigenvalues of one gain set's poses in
one call or in two halves side by side. Asserts nothing.

The default job (`{"ga": {"seed": 1}}`) runs once to give its result's gains; then each variant computes
their margins `--repeat` times (after three warm-up runs) and prints the mean wall and CPU time. Every
variant's margins must be the same numbers (it is checked); the committed settings are
`sim.margins.eigen.SPLIT_FROM` and the factor range beside the sweep (`sim.margins.report`).

Run: `python benchmarks/margins_threads.py` from the repository root (about half a minute).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from concurrent.futures import Future
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workers  # noqa: E402
from sim.margins import eigen, report  # noqa: E402
from workers.tuning import margins as job_margins  # noqa: E402
from workers.tuning import tuner as tuner_module  # noqa: E402


class _InThisThread:
    """An executor that runs what it is given at once, in the caller's thread."""

    def submit(self, function, *args):
        future = Future()
        future.set_result(function(*args))
        return future


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args(argv)
    captured = {}
    real = tuner_module.with_margins

    def capture(spec, scenario, result):
        captured.update(spec=spec, scenario=scenario, result=result)
        return real(spec, scenario, result)

    tuner_module.with_margins = capture
    try:
        workers.run(workers.validate_spec({"ga": {"seed": 1}}))
    finally:
        tuner_module.with_margins = real
    spec, scenario = captured["spec"], captured["scenario"]
    gains = np.array([captured["result"].gains[name] for name in spec.gain_names])[None]
    committed = (eigen.SPLIT_FROM, report._BESIDE)
    reference = None
    print(f"the default job's result's margins, mean of {args.repeat} runs each:")
    try:
        for split, beside in itertools.product((True, False), (True, False)):
            eigen.SPLIT_FROM = 8 if split else committed[0]
            report._BESIDE = committed[1] if beside else _InThisThread()
            for _ in range(3):
                found = job_margins.loop_margins(spec, scenario, gains)
            reference = reference or found
            assert found == reference, "a variant's margins differ"
            wall, cpu = time.perf_counter(), time.process_time()
            for _ in range(args.repeat):
                job_margins.loop_margins(spec, scenario, gains)
            wall, cpu = (time.perf_counter() - wall) / args.repeat, (time.process_time() - cpu) / args.repeat
            print(
                f"  eigenvalues of 20 poses {'in two halves' if split else 'in one call  '}, factor range "
                f"{'beside the sweep' if beside else 'after the sweep '}: "
                f"wall {wall * 1e3:5.1f} ms, cpu {cpu * 1e3:5.1f} ms"
            )
    finally:
        eigen.SPLIT_FROM, report._BESIDE = committed
    return 0


if __name__ == "__main__":
    sys.exit(main())
