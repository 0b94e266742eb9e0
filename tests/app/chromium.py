"""The headless Chromium the browser tests drive: where it is (None: not installed), the flags
that keep it from reaching the network or the user's profile on its own, and what a page may not
do (break its content-security policy, throw)."""

from __future__ import annotations

import os
import shutil

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "page_problems"]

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


def page_problems(tab) -> list[str]:
    """The list that collects a Playwright page's script errors and console errors (a policy
    violation is one) from now on; the test asserts it stays empty."""
    problems: list[str] = []

    def console(message) -> None:
        # a load that fails is logged as one: expected here (a 422, a 401 before the token, a service that is down)
        if message.type == "error" and not message.text.startswith("Failed to load resource"):
            problems.append(message.text)

    tab.on("console", console)
    tab.on("pageerror", lambda error: problems.append(f"script error: {error}"))
    return problems
