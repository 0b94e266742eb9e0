"""Settings of the workers and the job store, read from `HEXAROT_*` environment variables.

The HTTP service subclasses `Settings` and adds its own; the workers never import it. Nothing is
read at import time: `get_settings()` builds the settings on first use and caches them, one
instance per settings class (a subclass gets its own), and tests clear the cache
(`get_settings.cache_clear()`) after changing the environment. The service's settings are built on
these (`app.api.settings.get_settings`), so the service and the workers of one process agree.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import TypeVar

from pydantic import Field, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings", "get_settings", "default_database_path", "default_database_url"]


def default_database_path() -> Path:
    """`$XDG_DATA_HOME/hexarot-tune/jobs.db`, or `~/.local/share/hexarot-tune/jobs.db`."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "hexarot-tune" / "jobs.db"


def default_database_url() -> str:
    """The SQLite file of `default_database_path()` as an SQLAlchemy URL."""
    return f"sqlite:///{default_database_path()}"


class Settings(BaseSettings):
    """Store URL and queue timing. Environment: `HEXAROT_DATABASE_URL`, `HEXAROT_LEASE_SECONDS`, …"""

    model_config = SettingsConfigDict(env_prefix="HEXAROT_", extra="ignore")

    database_url: str = Field(
        default_factory=default_database_url,
        description="SQLAlchemy URL: sqlite:///path.db or postgresql+psycopg://user@host:port/db",
    )
    lease_seconds: float = Field(30.0, gt=0.0, le=86400.0, description="[s] a claimed job's lease")
    heartbeat_seconds: float = Field(5.0, gt=0.0, description="[s] period of lease renewal while a job runs")
    max_attempts: int = Field(
        3,
        ge=1,
        le=100,
        description="claims of a job whose lease expired (its worker died) before it fails; store faults do not count",
    )
    poll_seconds: float = Field(
        1.0, gt=0.0, le=60.0, description="[s] idle worker's wait between claims (each also marks it alive)"
    )
    idle_check_seconds: float = Field(
        0.05,
        gt=0.0,
        le=60.0,
        description=(
            "[s] how often an idle worker looks for a newly queued job between claims, with one cheap read "
            "(on PostgreSQL it is notified instead, and reads only if it cannot listen)"
        ),
    )
    store_retry_max_seconds: float = Field(
        10.0,
        gt=0.0,
        le=600.0,
        description=(
            "[s] longest wait between a worker's tries to reach a failing store: the wait grows with the "
            "outage, from 0.1 s up to this"
        ),
    )
    sqlite_busy_timeout_seconds: float = Field(30.0, gt=0.0, description="[s] SQLite busy timeout")
    log_level: str = Field("INFO", description="the worker process's logging level")
    worker_nice: int = Field(
        10,
        ge=0,
        le=19,
        description=(
            "how much `hexarot-tune worker` lowers its processes' scheduling priority (os.nice): a service "
            "on the same host then answers while the workers simulate (0: not at all)"
        ),
    )

    worker_threads: int = Field(
        0,
        ge=0,
        le=1024,
        description=(
            "simulation threads of each worker process (the compiled engine's); 0: the host's cores shared "
            "among the pool's processes, one each when there are at least as many processes as cores, whose "
            "threads would otherwise wait for each other's cores (a job's numbers are the same whatever the count)"
        ),
    )

    @model_validator(mode="after")
    def _heartbeat_within_lease(self):
        if self.heartbeat_seconds >= self.lease_seconds:
            raise ValueError(
                f"heartbeat_seconds ({self.heartbeat_seconds:g}) must be shorter than lease_seconds "
                f"({self.lease_seconds:g}), or a running job's lease expires between renewals"
            )
        return self


SettingsT = TypeVar("SettingsT", bound=Settings)


@lru_cache(maxsize=8)
def get_settings(settings_class: type[SettingsT] = Settings) -> SettingsT:
    """The process's settings of `settings_class` (`Settings` or a subclass), read from the
    environment once per class; `get_settings.cache_clear()` forgets them all."""
    return settings_class()
