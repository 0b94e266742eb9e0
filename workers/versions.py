"""Installed versions of this package and of what decides a run's numbers. Imports only the
standard library, so the CLI's `--version` and the service's document stay cheap to build."""

from __future__ import annotations

import importlib.metadata

__all__ = ["distribution_version", "PACKAGE"]

PACKAGE = "hexarot-tune"
"""This project's distribution name."""


def distribution_version(distribution: str = PACKAGE) -> str:
    """The installed version of `distribution`, or `0+unknown` from a source tree that is not installed."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown"
