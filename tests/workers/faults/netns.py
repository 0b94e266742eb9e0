"""Two network namespaces joined by a veth pair, and a partition between them by dropped packets.

Unlike the loopback proxy (`proxy.PgProxy`), whose kernel acknowledges every byte and answers every
keepalive probe, packets dropped here reach no peer at all: only the ends' own TCP timers
(keepalives, `tcp_user_timeout`) can tell the peer is gone, as across a real network partition.
A partition is a blackhole route on each side (the kernel discards what it would send there),
so neither end hears of it: no FIN, no RST, no ICMP. Creating namespaces needs root and
`ip netns`; `unavailable()` says why they cannot be had here.
"""

from __future__ import annotations

import os
import secrets
import subprocess

__all__ = ["SERVER_ADDRESS", "WORKER_ADDRESS", "Link", "unavailable"]

SERVER_ADDRESS = "10.213.77.1"
WORKER_ADDRESS = "10.213.77.2"
_PREFIX = 30


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise OSError(f"ip {' '.join(args)}: {done.stderr.strip()}")


def unavailable() -> str | None:
    """Why two namespaces cannot be created here (None: they can)."""
    if os.geteuid() != 0:
        return "creating network namespaces needs root"
    try:
        Link().close()
    except (OSError, FileNotFoundError) as exc:
        return f"cannot create network namespaces here: {exc}"
    return None


class Link:
    """Namespaces `server` and `worker`, at `SERVER_ADDRESS` and `WORKER_ADDRESS`, joined by a veth
    pair; `drop()` partitions them, `restore()` heals, `close()` deletes both (with the pair)."""

    def __init__(self):
        tag = secrets.token_hex(3)
        self.server, self.worker = f"hexarot-s-{tag}", f"hexarot-w-{tag}"
        self._dropping = False
        _ip("netns", "add", self.server)
        ends = ((self.server, f"hxs{tag}", SERVER_ADDRESS), (self.worker, f"hxw{tag}", WORKER_ADDRESS))
        try:
            _ip("netns", "add", self.worker)
            (server, server_end, _), (worker, worker_end, _) = ends
            _ip("link", "add", server_end, "netns", server, "type", "veth", "peer", worker_end, "netns", worker)
            for namespace, device, address in ends:
                _ip("-n", namespace, "addr", "add", f"{address}/{_PREFIX}", "dev", device)
                _ip("-n", namespace, "link", "set", device, "up")
                _ip("-n", namespace, "link", "set", "lo", "up")
        except OSError:
            self.close()
            raise

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def run_in(self, namespace: str) -> list[str]:
        """The command prefix that runs a command in `namespace` (as root)."""
        return ["ip", "netns", "exec", namespace]

    def drop(self) -> None:
        """Partition: each side discards every packet for the other."""
        self._routes("add")
        self._dropping = True

    def restore(self) -> None:
        """Heal the partition."""
        if self._dropping:
            self._routes("del")
            self._dropping = False

    def _routes(self, verb: str) -> None:
        _ip("-n", self.server, "route", verb, "blackhole", f"{WORKER_ADDRESS}/32")
        _ip("-n", self.worker, "route", verb, "blackhole", f"{SERVER_ADDRESS}/32")

    def close(self) -> None:
        for namespace in (self.worker, self.server):
            subprocess.run(["ip", "netns", "del", namespace], capture_output=True)
