"""Time-step convergence and long-run robustness of the integrated model."""

from __future__ import annotations

import numpy as np
import pytest

from monorail_env.config import load_scenario
from monorail_env.physics.simulator import TrainSimulator


def _acc_rms(sim_dt_s: float) -> dict[str, float]:
    sc = load_scenario(overrides={"n_cars": 2, "speed_kmh": 80.0, "sim_dt_s": sim_dt_s, "seed": 3,
                                  "irregularity": {"track_class": "B"}})
    run = TrainSimulator(sc).run(duration_s=8.0, record_rate_hz=250.0)
    cols = [c for c in run.columns if "_acc_vertical_" in c or "_acc_lateral_" in c or "angacc" in c]
    return {c: float(np.sqrt(np.mean(run[c].to_numpy() ** 2))) for c in cols}


def test_halving_the_time_step_changes_body_acceleration_rms_by_under_2_percent():
    coarse = _acc_rms(0.001)
    fine = _acc_rms(0.0005)
    for col, value in fine.items():
        assert coarse[col] == pytest.approx(value, rel=0.02), col


def test_sixty_seconds_at_80_kmh_on_class_c_no_nan_no_speed_drift():
    sc = load_scenario(overrides={"n_cars": 4, "speed_kmh": 80.0, "duration_s": 60.0,
                                  "irregularity": {"track_class": "C"}, "seed": 11})
    sim = TrainSimulator(sc)
    run = sim.run(record_rate_hz=100.0, progress=False)
    assert np.isfinite(run.to_numpy()).all()
    target = 80.0 / 3.6
    speeds = run[[f"car{c}_speed_mps" for c in range(4)]].to_numpy()
    # the speed controller holds the set speed: no drift between the first and last ten seconds
    first, last = speeds[:1000].mean(), speeds[-1000:].mean()
    assert abs(first - target) < 0.01 * target
    assert abs(last - target) < 0.01 * target
    assert abs(last - first) < 0.002 * target
    # distance run matches the speed (no slip of the bookkeeping)
    travelled = run["car0_s_m"].iloc[-1] - run["car0_s_m"].iloc[0]
    assert travelled == pytest.approx(target * (run["time_s"].iloc[-1] - run["time_s"].iloc[0]), rel=0.005)
    # tyres may lift off on class C (they do, briefly), but a force is never negative
    radial = run[[c for c in run.columns if c.endswith("_radial_N")]]
    assert radial.to_numpy().min() >= 0.0


@pytest.mark.parametrize("speed_kmh", [1e-6, 0.01, 0.1])
def test_low_speeds_settle_in_bounded_time(speed_kmh):
    """The fade-in is a beam length: at a crawl it would take hours; the settle is capped."""
    from monorail_env.physics.simulator import MAX_SETTLE_S

    sim = TrainSimulator(load_scenario(overrides={"n_cars": 1, "speed_kmh": speed_kmh, "duration_s": 0.1}))
    assert sim.settle_time_s == MAX_SETTLE_S
    run = sim.run(progress=False)
    assert np.isfinite(run.select_dtypes("number").to_numpy()).all()
