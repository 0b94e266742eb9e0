"""The compiled engine's cache in one default place (`sim.engines.cache`), in fresh interpreters: the
place is chosen when the engine is imported, so each case needs a process whose environment it sets."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from sim.engines.cache import default_cache_dir
from tests.helpers.jobs import REPO

# import the engine (numba and the kernel's module, no compilation) and print where numba will cache
_WHERE = (
    "import sim.engines.compiled as c, os, numba.core.config as n; "
    "print(os.environ['NUMBA_CACHE_DIR']); print(n.CACHE_DIR); print(c._kernel.run_blocks.stats.cache_path)"
)


def _where(env: dict, code: str = _WHERE) -> list[str]:
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, check=True)
    return done.stdout.split()


def _environment(**values: str) -> dict:
    env = {name: value for name, value in os.environ.items() if name not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    return {**env, **values}


def test_without_numba_cache_dir_the_kernel_is_cached_under_xdg_cache_home(tmp_path):
    variable, config, path = _where(_environment(XDG_CACHE_HOME=str(tmp_path)))
    expected = tmp_path / "hexarot-tune" / "numba"
    assert variable == config == str(expected)
    assert Path(path).parent == expected  # numba's folder for the kernel's source, inside it


def test_without_xdg_cache_home_it_is_under_the_home_directorys_cache(tmp_path):
    variable, _, path = _where(_environment(HOME=str(tmp_path)))
    assert variable == str(tmp_path / ".cache" / "hexarot-tune" / "numba")
    assert Path(path).is_relative_to(tmp_path)


def test_numba_cache_dir_is_honoured(tmp_path):
    chosen = tmp_path / "chosen"
    variable, config, path = _where(_environment(XDG_CACHE_HOME=str(tmp_path / "xdg"), NUMBA_CACHE_DIR=str(chosen)))
    assert variable == config == str(chosen)
    assert Path(path).parent == chosen
    assert not (tmp_path / "xdg").exists()


def test_numba_loaded_first_still_gets_the_default(tmp_path):
    """A process that imported numba before the engine (its config read without the variable)."""
    variable, config, path = _where(_environment(XDG_CACHE_HOME=str(tmp_path)), "import numba; " + _WHERE)
    assert variable == config == str(tmp_path / "hexarot-tune" / "numba")
    assert Path(path).parent == tmp_path / "hexarot-tune" / "numba"


def test_the_default_place_reads_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "hexarot-tune" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_cache_dir() == tmp_path / "home" / ".cache" / "hexarot-tune" / "numba"
