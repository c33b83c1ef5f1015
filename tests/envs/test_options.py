"""reset(options=...) changes the scenario; the env rebuilds (or reuses) the simulator correctly, which
is checked against a freshly made env with the same settings."""

from __future__ import annotations

import numpy as np
import pytest
from env_helpers import make, rollout
from gymnasium.utils.env_checker import data_equivalence

from monorail_env.config import load_vehicle

ZERO24 = np.zeros((15, 24))


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        assert data_equivalence(x, y, exact=True)


@pytest.mark.parametrize("options, rebuilt", [
    ({"speed_kmh": 60.0}, False),
    ({"track_class": "B"}, False),
    ({"track_class": None, "speed_kmh": 40.0}, False),
    ({"irregularity": {"psd": "fitted", "alpha": 4e-7}}, False),
    ({"load_case": "AW3"}, True),
    ({"sim_dt": 0.0005}, True),
])
def test_options_match_a_fresh_env(options, rebuilt):
    env = make("MonorailTrain-v0", episode_duration=1.0)
    rollout(env, ZERO24[:5], seed=0)
    sim_before = env.simulator
    env.reset(seed=1, options=options)
    assert (env.simulator is not sim_before) == rebuilt
    fresh = make("MonorailTrain-v0", episode_duration=1.0, **options)
    _same(rollout(env, ZERO24, seed=2), rollout(fresh, ZERO24, seed=2))


def test_speed_option_sets_the_speed_and_persists():
    env = make("MonorailSingleCar-v0", episode_duration=1.0)
    _, info = env.reset(seed=0, options={"speed_kmh": 36.0})
    assert info["speed_mps"] == pytest.approx(10.0, rel=1e-3)
    _, info = env.reset(seed=0)
    assert info["speed_mps"] == pytest.approx(10.0, rel=1e-3) and env.config["speed_kmh"] == 36.0


def test_n_cars_option_rebuilds_the_train_and_the_spaces():
    env = make("MonorailTrain-v0", episode_duration=1.0)
    obs, _ = env.reset(seed=0, options={"n_cars": 2})
    assert env.simulator.dof == 2 * 38 + 6  # 38 DOF per car, 6 per coupler bar (simulator docs)
    assert env.action_space.shape == (12,) and env.observation_space.shape == (18,) and obs.shape == (18,)
    assert len(env.action_names) == 12 and env.observation_names[-1] == "car1_angacc_yaw_radps2"
    _same(rollout(env, np.zeros((10, 12)), seed=4),
          rollout(make("MonorailTrain-v0", episode_duration=1.0, n_cars=2), np.zeros((10, 12)), seed=4))
    _, _, _, _, info = env.step(np.zeros(12))
    assert info["d2"].shape == (2,)


def test_load_case_option_changes_the_mass():
    env = make("MonorailSingleCar-v0", episode_duration=1.0)
    m0 = env.simulator.layout.cars[0].body_mass_kg
    env.reset(seed=0, options={"load_case": "AW3"})
    cb = load_vehicle().car_body
    expected_add = cb.head.passengers_aw3 * cb.passenger_mass_kg
    assert env.simulator.layout.cars[0].body_mass_kg - m0 == pytest.approx(expected_add, rel=1e-9)


def test_ctrl_dt_option_changes_dt_fps_and_episode_length():
    env = make("MonorailSingleCar-v0", episode_duration=0.2)
    env.reset(seed=0, options={"ctrl_dt": 0.02, "episode_duration": 0.1})
    assert env.dt == pytest.approx(0.02) and env.frame_skip == 20 and env.metadata["render_fps"] == 50
    steps = 0
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(np.zeros(6))
        steps += 1
    assert steps == 5 and info["time_s"] == pytest.approx(0.1)


def test_controlled_dampers_and_action_mode_options():
    env = make("MonorailSingleCar-v0", episode_duration=0.2)
    env.reset(seed=0, options={"controlled_dampers": "lateral", "action_mode": "current"})
    assert env.action_space.shape == (2,)
    info = env.step(np.ones(2))[4]
    assert info["commanded_damper_current"] == pytest.approx([2.0, 2.0])


def test_bad_options_name_the_option():
    env = make("MonorailSingleCar-v0", episode_duration=0.2)
    with pytest.raises(ValueError, match=r"options\['reward_scale'\]: unknown reset option"):
        env.reset(options={"reward_scale": 2.0})
    with pytest.raises(ValueError, match=r"load_case = 'AW9'"):
        env.reset(options={"load_case": "AW9"})
    env.reset(seed=0)  # still usable after a refused option
    assert env.config["load_case"] == "AW0"
    # refused after the train was rebuilt (the damper names only exist for the new train): rolled back
    with pytest.raises(ValueError, match="unknown damper 'car0_front_bogie_lateral_damper_x'"):
        env.reset(options={"n_cars": 2, "controlled_dampers": ["car0_front_bogie_lateral_damper_x"]})
    obs, _ = env.reset(seed=0)
    assert env.config["n_cars"] == 1 and obs.shape == (9,) and env.action_space.shape == (6,)
    assert env.step(np.zeros(6))[0].shape == (9,)
