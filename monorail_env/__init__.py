"""monorail-env: a straddle-type monorail train simulator, with Gymnasium environments.

Importing the package registers the environment ids with Gymnasium (idempotently; only entry-point
strings, nothing heavy is imported), so ``gymnasium.make("monorail_env:MonorailTrain-v0")`` works
from a fresh interpreter.
"""

from importlib.metadata import PackageNotFoundError, version

from .envs import register_envs as _register_envs
from .physics.compile_cache import configure as _configure_numba_cache

_configure_numba_cache()  # before any module of ours is compiled: a read-only install caches elsewhere

try:
    __version__ = version("monorail-env")
except PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"

_register_envs()
