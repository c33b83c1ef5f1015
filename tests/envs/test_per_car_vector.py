"""The per-car id as a Gymnasium VectorEnv: num_envs counts cars, its steps are the SB3 view's
(PerCarVecEnv) with the same seeds, both autoreset modes follow Gymnasium's conventions, and
Gymnasium's own vector wrappers run on it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs.per_car import PerCarVecEnv
from monorail_env.envs.per_car_vector import PerCarVectorEnv, make_per_car_vector_env

ID = "monorail_env:MonorailTrainPerCar-v1"
SHORT = {"episode_duration": 0.05}  # 5 control steps
#: What the id makes: MonorailTrain-v1's kwargs, shortened.
KWARGS = {**monorail_env.envs.ENV_SPECS["MonorailTrain-v1"], **SHORT}


class _Recorder(gym.vector.VectorWrapper):
    """Keeps the last step's raw output (under the normalising wrappers)."""

    def step(self, actions):
        self.last = self.env.step(actions)
        return self.last


def _actions(n_envs: int, steps: int) -> np.ndarray:
    return np.random.default_rng(3).uniform(-1, 1, (steps, n_envs, 6)).astype(np.float32)


def _stepped_alike(sb3: PerCarVecEnv, venv: PerCarVectorEnv, seed: int, steps: int):
    """Reset both with ``seed`` and step them with the same random actions, asserting at every step
    that observations, rewards and episode ends agree; yields (step, truncated, SB3's infos, venv's)."""
    sb3.seed(seed)
    ref_obs = sb3.reset()
    obs, _ = venv.reset(seed=seed)
    np.testing.assert_array_equal(obs, ref_obs)
    for step, act in enumerate(_actions(venv.num_envs, steps)):
        ref_obs, ref_rew, ref_done, ref_infos = sb3.step(act)
        obs, rew, term, trunc, infos = venv.step(act)
        np.testing.assert_array_equal(obs, ref_obs)
        np.testing.assert_allclose(rew, ref_rew, rtol=1e-6)  # SB3's rewards are float32
        np.testing.assert_array_equal(term | trunc, ref_done)
        yield step, trunc, ref_infos, infos


def test_make_vec_counts_cars_and_plain_make_points_to_it():
    venv = gym.make_vec(ID, num_envs=8, **SHORT)
    assert isinstance(venv, gym.vector.VectorEnv) and isinstance(venv.unwrapped, PerCarVectorEnv)
    assert venv.num_envs == 8 and venv.unwrapped.n_trains == 2
    assert venv.observation_space.shape == (8, venv.single_observation_space.shape[0])
    assert venv.action_space.shape == (8, 6)
    obs, info = venv.reset(seed=0)
    assert obs.shape == venv.observation_space.shape and list(info["car"]) == [0, 1, 2, 3] * 2
    np.testing.assert_array_equal(obs[:, -2:], [[c == 0, c == 3] for c in [0, 1, 2, 3] * 2])
    venv.close()
    with pytest.raises(ValueError, match=r"num_envs = 6: counts cars, so it must be a multiple of n_cars = 4"):
        gym.make_vec(ID, num_envs=6)
    with pytest.raises(ValueError, match="is a vector env of cars: use gym.make_vec"):
        gym.make(ID)
    two_car = gym.make_vec(ID, num_envs=6, n_cars=2, **SHORT)  # three two-car trains
    assert two_car.unwrapped.n_trains == 3 and two_car.num_envs == 6
    two_car.close()


def test_same_step_mode_is_the_sb3_view_of_cars():
    """With the same seeds, SAME_STEP gives PerCarVecEnv's observations, rewards and ends, and each
    car's final observation and episode summary where the trains reset."""
    sb3 = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailTrain-v1", **SHORT) for _ in range(2)])
    venv = make_per_car_vector_env(num_envs=8, autoreset_mode="SameStep", **KWARGS)
    for step, trunc, ref_infos, infos in _stepped_alike(sb3, venv, seed=11, steps=7):
        assert bool(trunc.all()) == (step == 4)
        if step == 4:
            for k in range(8):
                np.testing.assert_array_equal(infos["final_obs"][k], ref_infos[k]["terminal_observation"])
            summary = ref_infos[0]["episode_summary"]  # the train's, a list per car
            np.testing.assert_array_equal(infos["final_info"]["episode_summary"]["sperling_vertical"][:4],
                                          summary["sperling_vertical"])
    sb3.close()
    venv.close()


def test_next_step_mode_resets_a_step_later_and_runs_gymnasiums_wrappers():
    """NEXT_STEP: the ending step returns the last observation; the next one resets the trains (reward
    0, actions ignored) to the observation SAME_STEP returned at once, and the episodes then run a
    step behind. Gymnasium's vector wrappers (which need NEXT_STEP to normalise observations) count
    5-step episodes for every car."""
    same = make_per_car_vector_env(num_envs=4, autoreset_mode=AutoresetMode.SAME_STEP, **KWARGS)
    recorder = _Recorder(gym.make_vec(ID, num_envs=4, **SHORT))
    stats = gym.wrappers.vector.RecordEpisodeStatistics(recorder)
    wrapped = gym.wrappers.vector.NormalizeReward(gym.wrappers.vector.NormalizeObservation(stats), gamma=0.99)
    a_same, a_next = same.reset(seed=2)[0], wrapped.reset(seed=2)[0]
    acts = _actions(4, 8)
    same_out = [same.step(a) for a in acts[:7]]
    raw_next = []
    for a in acts[[0, 1, 2, 3, 4, 5, 5, 6]]:  # step 5's actions are ignored (the reset step)
        wrapped.step(a)
        raw_next.append(recorder.last)
    for k in range(5):
        want = same_out[k][0] if k < 4 else np.stack(same_out[k][4]["final_obs"])
        np.testing.assert_array_equal(raw_next[k][0], want)
    assert raw_next[4][3].all() and not raw_next[5][3].any()
    np.testing.assert_array_equal(raw_next[5][1], 0.0)
    np.testing.assert_array_equal(raw_next[5][0], same_out[4][0])  # the reset observation
    np.testing.assert_array_equal(raw_next[7][0], same_out[6][0])  # then a step behind
    assert list(stats.length_queue) == [5] * 4
    assert a_same.shape == a_next.shape
    same.close()
    wrapped.close()


def test_bad_input_is_refused_with_the_parameter_named():
    kwargs = KWARGS
    with pytest.raises(ValueError, match="num_envs = 0: must be a positive int"):
        make_per_car_vector_env(num_envs=0)
    with pytest.raises(ValueError, match="max_episode_steps = 5: .* give episode_duration"):
        make_per_car_vector_env(num_envs=4, max_episode_steps=5)
    with pytest.raises(ValueError, match="n_cars"):  # the env's own error for a bad n_cars
        make_per_car_vector_env(num_envs=4, n_cars=0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        make_per_car_vector_env(num_envs=4, autoreset_mode=AutoresetMode.DISABLED, **kwargs)
    with pytest.raises(ValueError, match="comfort_point_power"):
        make_per_car_vector_env(num_envs=4, comfort_point_power=0.0, **kwargs)
    with pytest.raises(ValueError, match="info_level = 'minimal'"):
        make_per_car_vector_env(num_envs=4, info_level="minimal", **kwargs)
    venv = make_per_car_vector_env(num_envs=4, **kwargs)
    with pytest.raises(ValueError, match="seed = .*no seed per car"):
        venv.reset(seed=[0, 1, 2, 3])
    with pytest.raises(ValueError, match=r"options\['n_cars'\]: changes the agents"):
        venv.reset(options={"n_cars": 2})
    with pytest.raises(ValueError, match=r"options\['speed_kmhh'\]: unknown reset option"):  # strict, as the train
        venv.reset(options={"speed_kmhh": 40.0})
    venv.reset(seed=0, options={"speed_kmh": 40.0})
    assert venv.trains[0].settings.speed_kmh == 40.0
    with pytest.raises(ValueError, match=r"actions: shape \(8, 6\); expected \(num_envs, 6\) = \(4, 6\)"):
        venv.step(np.zeros((8, 6), np.float32))
    venv.close()


LINE_ID = "monorail_env:MonorailLinePerCar-v1"


def test_the_line_ids_cars_are_the_sb3_view_of_line_trains_with_each_cars_preview():
    """``MonorailLinePerCar-v1``: the cars of MonorailLine-v1 trains (each car its own route preview),
    in SAME_STEP the SB3 view's observations, rewards and ends with the same seeds; ``gym.make`` refuses."""
    from monorail_env.envs.line import MonorailLineEnv
    from monorail_env.envs.per_car_vector import make_line_per_car_vector_env

    venv = gym.make_vec(LINE_ID, num_envs=8, **SHORT)
    trains = venv.unwrapped.trains
    assert venv.num_envs == 8 and len(trains) == 2 and all(isinstance(t, MonorailLineEnv) for t in trains)
    assert all(t.route_preview_at == "each_car" for t in trains)
    venv.close()
    with pytest.raises(ValueError, match=r"MonorailLinePerCar-v1 is a vector env of cars.*MonorailLine-v1"):
        gym.make(LINE_ID)
    line_kwargs = {**monorail_env.envs.LINE_ENV_SPECS["MonorailLine-v1"], "route_preview_at": "each_car", **SHORT}
    sb3 = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailLine-v1", **line_kwargs) for _ in range(2)])
    same = make_line_per_car_vector_env(num_envs=8, autoreset_mode="SameStep", **line_kwargs)
    assert len(list(_stepped_alike(sb3, same, seed=5, steps=6))) == 6
    sb3.close()
    same.close()
