"""The documentation pages in a real browser: headless Chromium against a real uvicorn server on a
free port, with a token set. Swagger UI and Redoc must render the API's operations from the
package's own assets (their scripts build the text checked here; the served HTML has none of it)
and break no rule of the pages' content-security policy but by refusing what is not this origin.

Skipped, saying so, where no Chromium is installed (`.ci/run` installs Debian's `chromium`).
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import threading

import httpx
import pytest
import uvicorn

from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.service import TEST_SETTINGS

from .chromium import CHROMIUM, CHROMIUM_ARGS

# slow: headless Chromium
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        CHROMIUM is None, reason="no Chromium on PATH (Debian: apt-get install chromium); the browser tests need one"
    ),
]

SUMMARY = "Submit a tuning job"
"""An operation's summary: in the document, not in the pages' HTML; rendered by their scripts."""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The service under uvicorn on a free loopback port, with a token, in a thread of this process."""
    folder = tmp_path_factory.mktemp("browser")
    settings = ApiSettings(database_url=f"sqlite:///{folder / 'jobs.db'}", api_token="browser-token", **TEST_SETTINGS)
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    config = uvicorn.Config(create_app(settings), log_level="warning", lifespan="on")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        if not thread.is_alive():
            pytest.fail("uvicorn did not start")
        thread.join(0.05)
    yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    server.should_exit = True
    thread.join(10)
    sock.close()


def chromium(url: str, tmp_path, *action: str) -> tuple[str, str]:
    """Run headless Chromium on `url` with `action` (`--dump-dom`, `--screenshot=…`): (stdout, the
    browser's log, where the page's console messages and policy violations are)."""
    args = [
        CHROMIUM,
        "--headless",
        *CHROMIUM_ARGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        "--enable-logging=stderr",
        "--v=0",
        "--window-size=1280,1000",
        # run the page's timers and fetches up to 10 s of virtual time before the dump
        "--virtual-time-budget=10000",
        *action,
        url,
    ]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120, env={**os.environ, "LANG": "C.UTF-8"})
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout, done.stderr


def _violations(log: str) -> list[str]:
    return [line for line in log.splitlines() if "Content Security Policy" in line]


@pytest.mark.parametrize("path", ["/docs", "/redoc"])
def test_the_docs_render_offline_under_their_policy(server, tmp_path, path):
    assert SUMMARY not in httpx.get(server + path).text  # so the text below is the script's work
    dom, log = chromium(server + path, tmp_path, "--dump-dom")
    assert SUMMARY in dom, log[-2000:]
    assert "List the workers seen" in dom and "Simulate one set of gains" in dom
    if path == "/docs":
        assert re.search(r'class="opblock opblock-post', dom)  # an operation, drawn by Swagger UI
    # the one thing refused: Redoc's footer logo from its CDN (an image of another origin)
    for line in _violations(log):
        assert "img-src" in line and "https://" in line, line
