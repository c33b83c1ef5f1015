"""Where numba keeps the compiled force kernel, and a note the first time it has to compile it.

numba caches compiled functions beside their source (``__pycache__``); an install the user cannot
write to (a system or read-only site-packages) would recompile the kernel (about 20 s) in every
new process. ``configure()`` points numba at ``$MONORAIL_NUMBA_CACHE_DIR``, or, when the package
folder is not writable and ``$NUMBA_CACHE_DIR`` is unset, at ``~/.cache/monorail_env/numba``.
``note_first_compile()`` logs once per process when no cached kernel is found, so the first
``gym.make`` does not pause without a word.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

LOG = logging.getLogger("monorail_env")
PACKAGE_DIR = Path(__file__).resolve().parent
#: Used when the package folder is read-only and the user has not chosen a numba cache folder.
USER_CACHE_DIR = Path.home() / ".cache" / "monorail_env" / "numba"
_noted = False


def configure() -> Path | None:
    """Choose numba's cache folder before the kernel module is compiled; returns it (None: numba's
    default, beside the sources)."""
    chosen = os.environ.get("MONORAIL_NUMBA_CACHE_DIR")
    if chosen is None and "NUMBA_CACHE_DIR" not in os.environ and not os.access(PACKAGE_DIR, os.W_OK):
        chosen = str(USER_CACHE_DIR)
    if chosen is None:
        return Path(os.environ["NUMBA_CACHE_DIR"]) if "NUMBA_CACHE_DIR" in os.environ else None
    Path(chosen).mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = chosen
    try:  # numba may have been imported already: its config is read at import
        from numba.core import config

        config.CACHE_DIR = chosen
    except ImportError:  # pragma: no cover - numba is a dependency
        pass
    return Path(chosen)


def _index_name() -> str:
    """numba's cache index file of the kernel: <module>.<function>-<line of its def>.py<version>.nbi."""
    import inspect
    import sys

    from .kernel import compute_forces

    line = inspect.getsourcelines(compute_forces.py_func)[1]
    return f"kernel.compute_forces-{line}.py{sys.version_info.major}{sys.version_info.minor}.nbi"


def cached_kernel_exists() -> bool:
    """Whether numba's index of the compiled force kernel (this source's) is where numba looks."""
    name = _index_name()
    folder = Path(os.environ["NUMBA_CACHE_DIR"]) if "NUMBA_CACHE_DIR" in os.environ else PACKAGE_DIR / "__pycache__"
    return folder.is_dir() and any(folder.rglob(name))


def note_first_compile() -> None:
    """Log, once per process, that the kernel is being compiled (no cache found)."""
    global _noted
    if _noted:
        return
    _noted = True
    if not cached_kernel_exists():
        where = os.environ.get("NUMBA_CACHE_DIR", str(PACKAGE_DIR / "__pycache__"))
        LOG.warning("monorail_env: compiling the force kernel for this machine (about 20 s, once; cached in %s)",
                    where)
