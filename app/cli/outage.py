"""Riding out a service that stops answering while a client follows a job (a restart, a redeploy).

The workers do not need the service: a job goes on while the service is down, so a follower
(`watch`, `submit --wait`) only has to wait for it to come back. `Outage` tracks one spell of
silence: it says once that the service is unreachable, waits a bounded, jittered back-off between
attempts, says once that the service answers again, and past `retry_seconds`
(HEXAROT_CLIENT_RETRY_SECONDS) gives up with one line. Only a failure to reach the service counts
(refused, reset, timed out, or a 502, 503 or 504 from a proxy or a service that is starting);
anything else the service answers (a 404 for a deleted job) is not retried.
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable

from .errors import ClientError, ServiceError, Unreachable

__all__ = ["Outage", "retryable", "RETRY_STATUS", "FIRST_DELAY", "MAX_DELAY"]

RETRY_STATUS = frozenset({502, 503, 504})
"""The status codes of a service that is not there yet: a gateway without its upstream, a store not ready."""

FIRST_DELAY = 0.2
"""[s] the first wait after a failure: a service that restarts at once is back within a few tenths."""

MAX_DELAY = 3.0
"""[s] the longest wait between two attempts, so a service that is back is seen within about 3 s."""

_GROWTH = 1.6  # each wait this much longer than the one before, up to MAX_DELAY


def retryable(exc: ClientError) -> bool:
    """Whether `exc` says the service could not be reached (rather than that it refused the request)."""
    if isinstance(exc, Unreachable):
        return True
    return isinstance(exc, ServiceError) and exc.status_code in RETRY_STATUS


def _seconds(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.1f} s"


def _reason(exc: ClientError) -> str:
    if isinstance(exc, Unreachable):
        return exc.reason
    if isinstance(exc, ServiceError):
        return f"HTTP {exc.status_code}"
    return str(exc)


class Outage:
    """The spells in which the service at `url` does not answer a follower of job `job_id`.

    retry_seconds: [s] how long one spell may last before the follower gives up (0: it gives up
    at the first failure, with that failure's own message). say: prints one line for a person.
    clock, sleep, jitter: time.monotonic, time.sleep and random.random, replaceable by a test.
    """

    def __init__(
        self,
        *,
        url: str,
        job_id: int,
        retry_seconds: float,
        say: Callable[[str], None],
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        jitter: Callable[[], float] = random.random,
    ):
        self.url = url
        self.job_id = job_id
        self.retry_seconds = retry_seconds
        self.say = say
        self.clock = clock
        self.sleep = sleep
        self.jitter = jitter
        self.since: float | None = None  # clock() at the spell's first failure; None while the service answers
        self._delay = FIRST_DELAY

    @property
    def ongoing(self) -> bool:
        """Whether the last request failed to reach the service (the next one should catch up)."""
        return self.since is not None

    def failed(self, exc: ClientError) -> None:
        """Note that a request did not reach the service (`retryable(exc)`): say so at the spell's
        first failure, then wait before the next attempt. Raises `Unreachable`, one line, once the
        spell has lasted `retry_seconds`; re-raises `exc` itself when retrying is off."""
        if self.retry_seconds <= 0:
            raise exc
        now = self.clock()
        limit = f"{self.retry_seconds:g} s"
        if self.since is None:
            self.since, self._delay = now, FIRST_DELAY
            self.say(
                f"the service at {self.url} is unreachable ({_reason(exc)}); job {self.job_id} goes on in the "
                f"workers; retrying for up to {limit}"
            )
        left = self.since + self.retry_seconds - now
        if left <= 0:
            away = _seconds(now - self.since)
            raise Unreachable(
                f"the service at {self.url} has been unreachable for {away} ({_reason(exc)}), past the {limit} "
                f"of HEXAROT_CLIENT_RETRY_SECONDS; job {self.job_id} goes on in the workers: "
                f"`hexarot-tune watch {self.job_id}` follows it again once the service is back",
                reason=_reason(exc),
            ) from exc
        # jittered, so that the followers of a restarted service do not all come back at one instant
        self.sleep(min(left, self._delay * (0.5 + self.jitter())))
        self._delay = min(MAX_DELAY, self._delay * _GROWTH)

    def answered(self, where: str) -> None:
        """The service answers again: end the spell, saying so with `where` (the job's state now)."""
        if self.since is None:
            return
        away, self.since = self.clock() - self.since, None
        self.say(f"the service at {self.url} answers again after {_seconds(away)}: job {self.job_id} {where}")
