"""Settings of the HTTP service: the workers' settings (store URL, lease, …) plus its own.

Read from `HEXAROT_*` environment variables, like the workers': `HEXAROT_HOST`, `HEXAROT_PORT`,
`HEXAROT_API_TOKEN`, `HEXAROT_ALLOW_NO_TOKEN`, `HEXAROT_MAX_BODY_BYTES`, … Nothing is read at
import time: `get_settings()` builds them on first use, on top of the workers' own
`workers.settings.get_settings()`, and caches them; tests clear both caches or pass settings to
`create_app`.
"""

from __future__ import annotations

from functools import lru_cache

from pydantic import Field, SecretStr, field_validator

from workers import Settings
from workers import get_settings as get_worker_settings

__all__ = ["ApiSettings", "get_settings"]


class ApiSettings(Settings):
    """The service's settings. Environment: `HEXAROT_HOST`, `HEXAROT_PORT`, `HEXAROT_API_TOKEN`, …"""

    host: str = Field("127.0.0.1", min_length=1, description="address the server listens on")
    port: int = Field(8000, ge=0, le=65535, description="TCP port the server listens on (0: any free port)")
    api_token: SecretStr | None = Field(
        None,
        description="when set, every request but /healthz needs `Authorization: Bearer <token>`",
    )
    allow_no_token: bool = Field(
        False,
        description="declare the network trusted: listen on a non-loopback address without a token",
    )
    events_poll_seconds: float = Field(
        0.1,
        gt=0.0,
        le=60.0,
        description=(
            "[s] how often an event stream of a running job reads the store (a job's end reaches "
            "`submit --wait` at most this late)"
        ),
    )
    evaluate_max_samples: int = Field(
        60_000,
        ge=1,
        description="most samples POST /evaluate simulates (60 s of path at the default 1 ms sample time)",
    )
    evaluate_max_series_samples: int = Field(
        20_000, ge=1, description="most samples of POST /evaluate?series=true (its answer grows with them)"
    )
    reevaluate_max_samples: int = Field(
        25_000_000,
        ge=1,
        description=(
            "most samples POST /jobs/{id}/reevaluate simulates (gain sets × the job's tuning and validation "
            "scenarios × samples per run; the default admits one individual of the largest job)"
        ),
    )

    max_body_bytes: int = Field(
        1_048_576,
        ge=1,
        description="largest request body accepted, in bytes (else 413); a job spec is a few kB",
    )

    @field_validator("api_token", mode="before")
    @classmethod
    def _empty_token_is_none(cls, value):
        # `HEXAROT_API_TOKEN=` (set but empty) must not mean "the empty string is the token"
        if value is None or (isinstance(value, str) and not value.strip()):
            return None
        return value


@lru_cache(maxsize=1)
def get_settings() -> ApiSettings:
    """The service's settings, read once: the workers' settings (`workers.settings.get_settings()`,
    so the service and the workers of one process agree on the store and the queue) plus the
    service's own fields from the environment."""
    return ApiSettings(**get_worker_settings().model_dump())
