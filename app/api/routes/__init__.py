"""The service's routers, one per resource: jobs, evaluate, workers, health."""

from __future__ import annotations

__all__ = ["evaluate", "health", "jobs", "workers"]
