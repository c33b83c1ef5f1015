"""Packaging: the shipped defaults are package data, so a wheel install can make every env.

The end-to-end check (a wheel installed into a fresh venv, every id made from an empty directory)
runs in .ci/run (``.ci/wheel_check.py``); here the wheel's file list is checked against the tree.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import monorail_env
from monorail_env.config import config_dir
from monorail_env.resources import packaged_configs, packaged_gains_file, packaged_hyperparams

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "monorail_env"


def _shipped_data() -> set[str]:
    """Every data file that must be inside the wheel, as wheel paths."""
    files = [*PACKAGE.glob("configs/*/*.yaml"), PACKAGE / "agents" / "controllers.yaml",
             *PACKAGE.glob("agents/hyperparams/*.yml")]
    return {p.relative_to(REPO).as_posix() for p in files}


def test_defaults_are_read_from_the_package():
    assert config_dir().resolve() == (PACKAGE / "configs").resolve()
    for path in (packaged_configs(), packaged_gains_file(), packaged_hyperparams()):
        assert path.resolve().is_relative_to(PACKAGE.resolve()), path
        assert path.exists(), path


def test_repository_copies_are_links_to_the_packaged_files():
    """The top-level configs/ and agents/ files users read are the packaged ones, not copies."""
    for link, target in ((REPO / "configs", packaged_configs()), (REPO / "agents" / "controllers.yaml",
                         packaged_gains_file()), (REPO / "agents" / "hyperparams", packaged_hyperparams())):
        assert link.is_symlink(), link
        assert link.resolve() == target.resolve()


def test_version_is_the_installed_distribution_version():
    from importlib.metadata import version

    assert monorail_env.__version__ == version("monorail-env")


@pytest.mark.slow
def test_wheel_contains_every_shipped_default(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "--wheel-dir", str(tmp_path), str(REPO)], check=True)
    (wheel,) = tmp_path.glob("monorail_env-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(_shipped_data() - names)
    assert not missing, f"not in the wheel: {missing}"
    assert "monorail_env/configs/vehicle/chongqing_line3.yaml" in names
