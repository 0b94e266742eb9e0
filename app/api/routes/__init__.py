"""The service's routers, one per resource: jobs, algorithms, evaluate, paths, workers, health."""

from __future__ import annotations

__all__ = ["algorithms", "evaluate", "health", "jobs", "paths", "workers"]
