"""Where the shipped defaults live: package data, found with ``importlib.resources``.

The default vehicle, tracks and scenarios (``configs/``), the classical laws' gains
(``agents/controllers.yaml``) and the zoo hyperparameters (``agents/hyperparams/``) are files inside
the installed package, so a wheel install can make every env. The repository's top-level
``configs/``, ``agents/controllers.yaml`` and ``agents/hyperparams`` are symbolic links to these
files, so there is one copy of each.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def package_path(*parts: str) -> Path:
    """A file or folder shipped inside the ``monorail_env`` package, as a filesystem path."""
    return Path(str(resources.files("monorail_env").joinpath(*parts)))


def packaged_configs() -> Path:
    """The shipped ``configs/`` folder (``vehicle/``, ``track/``, ``scenario/``)."""
    return package_path("configs")


def packaged_gains_file() -> Path:
    """The shipped gains of the classical laws."""
    return package_path("agents", "controllers.yaml")


def packaged_hyperparams() -> Path:
    """The shipped rl-baselines3-zoo hyperparameter files."""
    return package_path("agents", "hyperparams")
