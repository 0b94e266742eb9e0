"""The `hexarot-tune` processes the end-to-end and browser tests run (service, workers): started
with their output in a log file of the working folder, stopped with SIGTERM as an operator would,
or killed with SIGKILL as a crash would."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from pathlib import Path
from typing import IO

__all__ = ["free_port", "start_cli", "stop_all", "kill"]


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now, for a server a test starts."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_cli(workdir: Path, env: dict, name: str, args: list[str]) -> tuple[subprocess.Popen, IO[bytes]]:
    """`python -m app.cli ARGS` in `workdir`, its output in `workdir/NAME.log`; (process, log)."""
    log = open(workdir / f"{name}.log", "wb")  # noqa: SIM115 - closed by stop_all
    process = subprocess.Popen(
        [sys.executable, "-m", "app.cli", *args],
        cwd=workdir,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    return process, log


def stop_all(processes: list[tuple[subprocess.Popen, IO[bytes]]]) -> None:
    """SIGTERM every process (a worker finishes its generation and exits), wait, kill the stragglers."""
    for process, _ in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
    for process, log in processes:
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()


def kill(process: subprocess.Popen) -> None:
    """SIGKILL `process` (no clean-up, no goodbye to its clients, as a crash) and wait for it to be
    gone; its log is closed by stop_all with the others."""
    process.kill()
    process.wait(timeout=30)
