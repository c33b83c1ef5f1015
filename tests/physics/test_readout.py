"""The compiled post-step reads (``physics.readout``) against the numpy expressions they replace."""

from __future__ import annotations

import numpy as np
import pytest

from monorail_env.physics import kernel as K
from monorail_env.physics.readout import all_finite, take_mean_squares


def _numpy_take(acc: np.ndarray, n_cars: int, first: int) -> np.ndarray:
    """0.5.1's ``TrainSimulator._take_ms``: a reshaped view, one division, one reset."""
    view = acc.reshape(n_cars, K.N_SENSOR_POINTS, K.N_FILTERS, K.ACC_NCOL)
    part = view[:, :, first:first + 2, :]
    ms = part[..., K.ACC_SUM] / np.maximum(part[..., K.ACC_COUNT], 1.0)
    view[:, :, first:first + 2, K.ACC_SUM] = 0.0
    view[:, :, first:first + 2, K.ACC_COUNT] = 0.0
    return ms


@pytest.mark.parametrize("n_cars", [1, 4])
@pytest.mark.parametrize("first", [K.F_SPERLING_VERTICAL, K.F_ISO_WK])
def test_mean_squares_and_reset_are_numpys_bit_for_bit(n_cars, first):
    rng = np.random.default_rng(n_cars + 10 * first)
    acc = rng.uniform(0.0, 3.0, (n_cars * K.N_SENSOR_POINTS * K.N_FILTERS, K.ACC_NCOL))
    acc[:, K.ACC_COUNT] = rng.integers(0, 12, acc.shape[0])  # some channels counted nothing yet
    acc[0, K.ACC_COUNT] = 0.0
    want_acc = acc.copy()
    want = _numpy_take(want_acc, n_cars, first)
    got = take_mean_squares(acc, first, np.full((n_cars, K.N_SENSOR_POINTS, 2), np.nan))
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(acc, want_acc)  # the same columns zeroed, the others (velocity, other filters) kept
    assert (acc[:, K.ACC_VELOCITY] != 0).all()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize(("which", "index"), [(0, 0), (0, 89), (1, 0), (1, 39)])
def test_all_finite_finds_one_bad_element_in_either_array(bad, which, index):
    a = np.linspace(-1e300, 1e300, 90)
    b = np.ones(80)[::2]  # a strided view, as the spin rates are (a column of tyre_out)
    assert all_finite(a, b)
    (a, b)[which][index] = bad
    assert not all_finite(a, b)


def test_all_finite_takes_float32():
    obs = np.ones(5, dtype=np.float32)
    assert all_finite(np.ones(3), obs)
    obs[3] = np.nan
    assert not all_finite(np.ones(3), obs)


def test_large_finite_values_are_finite():
    """The check the env made before 0.5.2 summed the readings; this one looks at each element, so
    finite values whose sum overflows are still finite."""
    a = np.full(4, 1.7e308)
    assert not np.isfinite(a.sum()) and all_finite(a, a)


def test_a_non_finite_spin_or_velocity_stops_the_simulator():
    """``TrainSimulator.step``'s check (``all_finite`` on MuJoCo's velocities and the kernel's spin
    states): a NaN or inf written into either after a reset is caught at the next step."""
    from monorail_env.config import load_scenario
    from monorail_env.physics.simulator import SimulationDiverged, TrainSimulator

    sim = TrainSimulator(load_scenario(overrides={"n_cars": 1}))
    sim.step(2)
    sim.reset(seed=1)
    sim.outputs["tyre_out"][5, K.TO_SPIN_ABS] = np.nan
    with pytest.raises(SimulationDiverged, match="non-finite"):
        sim.step(1)
    sim.reset(seed=1)
    sim.step(1)
    sim.data.qvel[3] = np.inf
    with pytest.raises(SimulationDiverged, match="non-finite"):
        sim.step(1)
