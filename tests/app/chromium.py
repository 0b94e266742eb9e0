"""The headless Chromium the browser tests drive: where it is (None: not installed) and the flags
that keep it from reaching the network or the user's profile on its own."""

from __future__ import annotations

import os
import shutil

__all__ = ["CHROMIUM", "CHROMIUM_ARGS"]

_FOUND = ("/usr/bin/chromium", shutil.which("chromium") or "", shutil.which("chromium-browser") or "")
CHROMIUM = next((path for path in _FOUND if path and os.path.exists(path)), None)

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
