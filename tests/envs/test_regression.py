"""Behaviour kept across refactors: trajectories recorded with 0.2.0 (commit a42d8e4) and 0.3.0
(commit 92174bd), by tests/data/make_trajectory_reference.py, against today's code with the same
physics formulation."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "data"


def _maker():
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_trajectory_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_observations_are_bit_identical_to_0_2_0_with_its_tyre_formulation():
    """The refactors since 0.2.0 left its physics alone: with the hinged tyres (``tyre_spin="mujoco"``)
    the same seeds and actions give the same observations bit for bit. Rewards agree to 1e-9: they
    sum the kernel's weighted-acceleration accumulators, whose last bits follow the compiler's
    (fast-math) scheduling of the whole kernel."""
    reference = np.load(DATA / "trajectory_0.2.0.npz")
    now = _maker().record({"tyre_spin": "mujoco"})
    assert set(now) == set(reference.files)
    for key in reference.files:
        if key.endswith("_obs"):
            np.testing.assert_array_equal(now[key], reference[key], err_msg=key)
        else:
            np.testing.assert_allclose(now[key], reference[key], rtol=1e-9, atol=1e-12, err_msg=key)


def test_the_kernel_formulation_rides_the_same_trajectory_closely():
    """The default formulation is the same physics: the same 40 steps of observations within a
    small fraction of their scale (the formulations' own tolerances: tests/physics/test_tyre_spin.py)."""
    reference = np.load(DATA / "trajectory_0.2.0.npz")
    now = _maker().record({})
    for key in (k for k in reference.files if k.endswith("_obs")):
        scale = np.abs(reference[key]).max(axis=0) + 1e-9
        assert (np.abs(now[key] - reference[key]) / scale).max() < 0.01, key


def test_observations_are_bit_identical_to_0_3_0_with_the_kernel_formulation():
    """The refactors since 0.3.0 (env settings and step statistics, one irregularity type, the
    kernel's declared interface, named tyre kinds, 0.5.4's square-root-free friction saturation)
    left the default formulation alone: 0.3.0's trajectory (recorded at 92174bd), its observations
    bit for bit. Rewards agree to 1e-9, as in the 0.2.0 test: they sum the kernel's
    weighted-acceleration accumulators, whose last bits follow the compiler's (fast-math) scheduling
    of the whole kernel (bit for bit until 0.5.3; 0.5.4's edit of the slip forces, which changes no
    tyre force, moved MonorailTrain-v1's by 1e-12 of their scale)."""
    reference = np.load(DATA / "trajectory_0.3.0.npz")
    now = _maker().record({})
    assert set(now) == set(reference.files)
    for key in reference.files:
        if key.endswith("_obs"):
            np.testing.assert_array_equal(now[key], reference[key], err_msg=key)
        else:
            np.testing.assert_allclose(now[key], reference[key], rtol=1e-9, atol=1e-12, err_msg=key)
