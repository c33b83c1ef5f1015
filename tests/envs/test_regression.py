"""Behaviour kept across refactors: trajectories recorded with 0.2.0 (commit a42d8e4) and 0.3.0
(commit 92174bd), by tests/data/make_trajectory_reference.py, against today's code with the same
physics formulation."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import llvmlite.binding as llvm
import numpy as np

DATA = Path(__file__).resolve().parents[1] / "data"


def _maker():
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_trajectory_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _gap_over_scale(now: np.ndarray, reference: np.ndarray) -> float:
    """The largest difference of two recorded trajectories, each column over its largest magnitude."""
    scale = np.abs(reference).max(axis=0) + 1e-9
    return float((np.abs(now - reference) / scale).max())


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
        assert _gap_over_scale(now[key], reference[key]) < 0.01, key


def test_the_kernel_formulation_stays_within_the_euler_steps_error_of_0_3_0():
    """The refactors since 0.3.0 (env settings and step statistics, one irregularity type, the
    kernel's declared interface, named tyre kinds, 0.5.4's square-root-free friction saturation)
    left the default formulation's observations bit for bit as 0.3.0 recorded them (92174bd) until
    0.5.6. 0.5.7 put each kernel-spin bogie's MuJoCo frame at its centre of mass: the same rigid
    body, which moves the discrete trajectory by the explicit Euler step's first-order error only
    (tests/physics/test_assembly.py: the two differ half as much at half the step). Observations
    and rewards stay within a tenth of the formulations' own 1 % tolerance of 0.3.0's."""
    reference = np.load(DATA / "trajectory_0.3.0.npz")
    now = _maker().record({})
    assert set(now) == set(reference.files)
    for key in reference.files:
        assert _gap_over_scale(now[key], reference[key]) < 1e-3, key


def test_observations_are_bit_identical_to_0_5_7_with_the_kernel_formulation():
    """0.5.7's default-formulation trajectory (trajectory_0.5.7.npz, recorded by the commit that
    added it, with the bogie frames at their centres of mass): observations bit for bit; rewards to
    1e-9, as above (the kernel's weighted-acceleration accumulators follow the compiler's
    scheduling of the whole kernel). Bit for bit on the CPU kind that recorded it (its LLVM name is
    in the file): numba compiles the kernel for the host, and fast-math code differs in its last
    bits between instruction sets (on an Intel Xeon and an AMD EPYC (znver3) VM one float32
    observation of 5 904 differed by one unit in the last place). Elsewhere the observations are
    held to 1e-6 of their scale, a few float32 units and a hundredth of what 0.5.7's own change
    moved them by (1.2e-4)."""
    reference = np.load(DATA / "trajectory_0.5.7.npz")
    now = _maker().record({})
    recorded = set(reference.files) - {"host_cpu"}
    assert set(now) == recorded
    same_cpu = str(reference["host_cpu"]) == llvm.get_host_cpu_name()
    for key in recorded:
        if key.endswith("_obs") and same_cpu:
            np.testing.assert_array_equal(now[key], reference[key], err_msg=key)
        elif key.endswith("_obs"):
            assert _gap_over_scale(now[key], reference[key]) < 1e-6, key
        else:
            np.testing.assert_allclose(now[key], reference[key], rtol=1e-9, atol=1e-12, err_msg=key)
