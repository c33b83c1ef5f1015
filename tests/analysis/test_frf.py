"""The FRF of the linearised car against a sine-profile simulation and the quasi-static closed form."""

from __future__ import annotations

import numpy as np
import pytest

from monorail_env.analysis.frf import INPUTS, frequency_response
from monorail_env.analysis.frf_cli import main
from monorail_env.config import load_scenario
from monorail_env.physics.simulator import TrainSimulator


def _smooth(n_cars: int = 1) -> TrainSimulator:
    return TrainSimulator(load_scenario(overrides={"n_cars": n_cars, "irregularity": {"psd": "none"}}))


def _sine_amplitude(name: str, f_hz: float, direction: str, amp_m: float = 1e-3) -> float:
    """Steady amplitude of car 0's floor-centre acceleration on a sine profile, per metre: the full
    nonlinear simulation, fitted over the last 3 s of 6 s."""
    sim = _smooth()
    k = 2 * np.pi * f_hz / sim.scenario.speed_mps
    s = np.arange(sim.profiles.shape[0]) * sim.profile_ds_m
    for column, weight in INPUTS[name].items():
        sim.profiles[:, column] = weight * amp_m * np.sin(k * s)
    df = sim.run(6.0, record_rate_hz=1000, progress=False)
    t = df.time_s.to_numpy()
    late = t > 3.0
    y = df[f"car0_centre_acc_{direction}_mps2"].to_numpy()[late]
    phase = 2 * np.pi * f_hz * t[late]
    basis = np.column_stack([np.ones(late.sum()), np.cos(phase), np.sin(phase)])
    c = np.linalg.lstsq(basis, y, rcond=None)[0]
    return float(np.hypot(c[1], c[2]) / amp_m)


@pytest.fixture(scope="module")
def single_car_frf():
    return frequency_response(_smooth(), np.array([0.05, 2.0, 5.0]), inputs=("vertical", "alignment"))


def _h(df, name, f_hz, direction):
    row = df[(df.input == name) & (df.frequency_hz == f_hz) & (df.car == 0) & (df.point == "centre")
             & (df.direction == direction)]
    return float(row.magnitude_mps2_per_m.item())


@pytest.mark.parametrize(("name", "direction", "tolerance"), [("vertical", "vertical", 0.02),
                                                                 ("alignment", "lateral", 0.05)])
@pytest.mark.parametrize("f_hz", [2.0, 5.0])
def test_frf_matches_a_sine_profile_simulation(single_car_frf, name, direction, tolerance, f_hz):
    assert _h(single_car_frf, name, f_hz, direction) == pytest.approx(_sine_amplitude(name, f_hz, direction),
                                                                      rel=tolerance)


def test_a_long_wave_is_followed_rigidly(single_car_frf):
    """A 0.05 Hz wave (444 m long at 80 km/h) lifts the whole car with the beam: a = omega^2 z."""
    omega = 2 * np.pi * 0.05
    assert _h(single_car_frf, "vertical", 0.05, "vertical") == pytest.approx(omega**2, rel=0.02)
    assert _h(single_car_frf, "alignment", 0.05, "lateral") == pytest.approx(omega**2, rel=0.02)
    # and the inputs do not cross: vertical profile, lateral floor (the car is symmetric)
    assert _h(single_car_frf, "vertical", 2.0, "lateral") < 1e-6 * _h(single_car_frf, "vertical", 2.0, "vertical")


def test_bad_inputs_are_refused():
    sim = _smooth()
    with pytest.raises(ValueError, match="inputs"):
        frequency_response(sim, np.array([1.0]), inputs=("cant",))
    with pytest.raises(ValueError, match="Nyquist"):
        frequency_response(sim, np.array([600.0]))


def test_cli_writes_the_table_and_the_figure(tmp_path, capsys):
    out = tmp_path / "frf"
    assert main(["--n-cars", "1", "--points", "12", "--fmax-hz", "20", "--inputs", "vertical,alignment",
                 "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"frf.csv", "frf.md", "frf.png"}
    assert "| vertical | 0 | vertical |" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--inputs", "cant", "--out", str(tmp_path / "x")])
