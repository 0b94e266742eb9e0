"""Where the compiled engine's numba build is cached: one place every process of a user shares.

numba caches a compiled kernel beside its source (`__pycache__`) unless `NUMBA_CACHE_DIR` names a
directory. A process that set it and one that did not (the quickstart and a plain
`hexarot-tune worker`, say) then kept two caches, and the second compiled the kernel again (about
a minute). So the compiled engine sets one default before numba reads it: `NUMBA_CACHE_DIR` when
the environment gives it, else `$XDG_CACHE_HOME/hexarot-tune/numba` (`~/.cache/hexarot-tune/numba`
without XDG_CACHE_HOME). The service, the workers, the quickstart, CI and the tests all load the
engine through `sim.engines.compiled`, so they share that place. numba keys its cache files by
the kernel's source path, so two checkouts can share the directory without mixing their builds.
A directory that cannot be created or written makes numba fall back to `__pycache__`.

`sim.engines.warm.load_kernel()` compiles the kernel or loads it from the cache and says which.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["CACHE_VARIABLE", "default_cache_dir", "use_shared_cache"]

CACHE_VARIABLE = "NUMBA_CACHE_DIR"
"""numba's environment variable for its cache directory; honoured when set."""


def default_cache_dir() -> Path:
    """`$XDG_CACHE_HOME/hexarot-tune/numba`, or `~/.cache/hexarot-tune/numba` without XDG_CACHE_HOME."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hexarot-tune" / "numba"


def use_shared_cache() -> Path:
    """Set `NUMBA_CACHE_DIR` to `default_cache_dir()` unless the environment sets it; returns it.

    Call it before the kernel's module is imported: numba chooses a jitted function's cache when
    the function is defined. numba reads the variable when it is imported, and again when it
    compiles if the environment changed; where numba is loaded already, its settings are read anew.
    """
    given = os.environ.get(CACHE_VARIABLE)
    if given:
        return Path(given)
    chosen = default_cache_dir()
    os.environ[CACHE_VARIABLE] = str(chosen)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.reload_config()
    return chosen
