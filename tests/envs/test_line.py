"""MonorailLine-v1 (envs/line.py): windows of a line, the speed following the line's profile, the
bus and route-map observations, the reset options that fix a window, and gymnasium's checker."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import monorail_env  # noqa: F401  (registers the ids)
from monorail_env.envs import ENV_SPECS, LINE_ENV_IDS, V1_KWARGS

ID = "monorail_env:MonorailLine-v1"


def _zero(env: gym.Env) -> np.ndarray:
    return np.zeros(env.action_space.shape, dtype=np.float32)


def test_the_line_id_is_registered_apart_and_keeps_the_v1_settings() -> None:
    assert LINE_ENV_IDS == ("MonorailLine-v1",)
    assert "MonorailLine-v1" not in ENV_SPECS  # the MonorailTrainEnv ids keep their semantics
    env = gym.make(ID)
    u = env.unwrapped
    for key, value in V1_KWARGS.items():
        assert getattr(u.settings, key) == value, key
    assert u.settings.observe_speed and u.observe_load and u.observe_route_preview
    env.close()


def test_check_env() -> None:
    env = gym.make(ID)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_fixed_window_load_and_class_and_the_observations() -> None:
    """Reset options fix the window on the reference line; the bus's car masses are the layout's;
    the preview is the sampled alignment's curvature and roll at the head car and ahead of it."""
    env = gym.make(ID, comfort_baseline="none")
    u = env.unwrapped
    obs, info = env.reset(seed=3, options={"route": "reference", "window_start_m": 200.0, "load_cases": ["AW3"],
                                           "track_classes": ["A"]})
    assert (info["route"], info["window_start_m"], info["load_case"], info["track_class"]) == (
        "chongqing_line3_reference", 200.0, "AW3", "A")
    assert info["route_seed"] == -1
    sim = u.simulator
    np.testing.assert_allclose(obs[u.observation_structure["car_mass"]],
                               [c.total_mass_kg / 1000 for c in sim.layout.cars], rtol=1e-6)
    assert sim.layout.load_case == "AW3"
    dist = u.preview_distances_m
    n = len(dist)
    a = sim.alignment
    for _ in range(300):  # into the R100 curve's entry transition (it starts at 270 m)
        obs, *_ = env.step(_zero(env))
        s = float(sim.car_position_m[0])
        block = obs[u.observation_structure["route_preview"]]
        np.testing.assert_allclose(block[:n], np.interp(s + dist, a.s_m, a.curvature_1pm), atol=1e-6)
        np.testing.assert_allclose(block[n:], np.interp(s + dist, a.s_m, a.roll_rad), atol=1e-6)
    assert block[n - 1] > 1e-3  # 40 m ahead is in the curve: the preview sees it
    speed = obs[u.observation_structure["speed"]][0]
    assert speed == pytest.approx(float(sim.car_speed_mps.mean()), rel=1e-6)
    # the same seed and options give the same episode start
    obs2, _ = env.reset(seed=3)
    obs3, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs2, obs3)
    env.close()


def test_the_train_follows_the_profile_into_a_station() -> None:
    """From 1 250 m on the reference line (braking from the R300 curve's speed into station B): the
    mean car speed within 0.1 m/s of the plan, the 1 s mean deceleration within 10 % of the 1.0 m/s^2
    service rate (the cars' longitudinal oscillation on the couplers rides on it), and the episode
    ends at the station's approach."""
    env = gym.make(ID, comfort_baseline="none", route="reference", window_start_m=1250.0,
                   load_cases=["AW0"], track_classes=["A"], episode_duration=40.0)
    env.reset(seed=0)
    rows = []
    while True:
        _, _, terminated, truncated, info = env.step(_zero(env))
        rows.append((info["head_position_m"], info["speed_mps"], info["planned_speed_mps"]))
        if terminated or truncated:
            break
    assert info["truncation_reason"] == "station_stop"
    s, v, plan = np.array(rows).T
    assert np.abs(v - plan).max() < 0.1
    u = env.unwrapped
    assert plan[-1] < u.route.rules.min_episode_speed_mps <= plan[-2]
    window = 100  # 1 s of 10 ms steps
    mean_v = np.convolve(v, np.ones(window) / window, mode="valid")
    acc = (mean_v[window:] - mean_v[:-window]) / 1.0
    assert acc.min() > -1.1 and acc.max() < 0.1
    assert acc.min() < -0.9  # it does brake at the service rate
    env.close()


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="speed_kmh"):
        gym.make(ID, speed_kmh=50.0)
    with pytest.raises(ValueError, match="route = 'nowhere'"):
        gym.make(ID, route="nowhere")
    with pytest.raises(ValueError, match="load_cases"):
        gym.make(ID, load_cases=["AW9"])
    env = gym.make(ID, comfort_baseline="none", route="reference")
    with pytest.raises(ValueError, match="window_start_m = 1433.0"):
        env.reset(seed=0, options={"window_start_m": 1433.0})  # 2 m before station B: 2 m/s planned
    _, info = env.reset(seed=0)  # the refused option left the window to be drawn
    assert info["window_start_m"] != 1433.0
    assert env.unwrapped.speed_profile.speed_mps(info["window_start_m"]) >= 3.0
    env.close()


def test_vector_env_and_pickle_give_the_single_envs_episodes() -> None:
    """gym.make_vec builds the threaded vector env of MonorailLineEnv: its first env is the single env
    with the same seed, bit for bit; a pickled env rebuilds with the same settings."""
    import pickle

    venv = gym.make_vec(ID, num_envs=2, episode_duration=0.2)
    assert type(venv).__name__ == "ThreadedVectorEnv"
    obs, info = venv.reset(seed=[1, 2])
    assert info["route_seed"].dtype.kind == "i"
    env = gym.make(ID, episode_duration=0.2)
    single, _ = env.reset(seed=1)
    np.testing.assert_array_equal(obs[0], single)
    for _ in range(5):
        obs, *_ = venv.step(np.zeros((2, *venv.single_action_space.shape), dtype=np.float32))
        single, *_ = env.step(_zero(env))
    np.testing.assert_array_equal(obs[0], single)
    venv.close()
    env.reset(seed=4, options={"episode_duration": 0.3, "load_cases": ["AW2"]})  # both persist, and pickle
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    assert type(copy).__name__ == "MonorailLineEnv" and copy._line_kwargs == env.unwrapped._line_kwargs
    assert copy.settings.episode_duration == 0.3 and copy._line_kwargs["load_cases"] == ("AW2",)
    np.testing.assert_array_equal(copy.reset(seed=4)[0], env.unwrapped.reset(seed=4)[0])
    env.close()


@pytest.mark.slow
def test_the_loaded_train_stays_below_each_curves_permitted_speed() -> None:
    """AW3 from station A through the R100 curve and on to line speed (60 s): wherever any part of the
    train is in a curve, the mean car speed stays below that curve's permitted speed."""
    env = gym.make(ID, comfort_baseline="none", route="reference", window_start_m=140.0, load_cases=["AW3"],
                   track_classes=["A"], episode_duration=60.0)
    env.reset(seed=0)
    rows = []
    for _ in range(6000):
        _, _, terminated, truncated, info = env.step(_zero(env))
        rows.append((info["head_position_m"], info["speed_mps"]))
        if terminated or truncated:
            break
    assert info.get("truncation_reason") == "time_limit"
    s, v = np.array(rows).T
    u = env.unwrapped
    length = u._train_extent(u.config, 4)[0]
    checked = 0
    for c in u.route.curves:
        zone = (s >= c.start_m) & (s <= c.end_m + length)
        if zone.any():
            assert v[zone].max() < c.permitted_speed_mps, c
            checked += 1
    assert checked >= 2
    env.close()


def test_each_car_reads_its_own_route_preview() -> None:
    """``route_preview_at="each_car"``: every car's block is the sampled alignment's curvature and
    roll ahead of that car's own position (independent of the route's fast preview), the head car's
    block is the default preview, and a per-car agent sees its car's block and the shared speed."""
    from monorail_env.envs.per_car import CarSlices

    env = gym.make(ID, comfort_baseline="none", route_preview_at="each_car")
    head = gym.make(ID, comfort_baseline="none")
    u, h = env.unwrapped, head.unwrapped
    opts = {"route": "reference", "window_start_m": 200.0, "load_cases": ["AW0"], "track_classes": ["A"]}
    obs, _ = env.reset(seed=3, options=opts)
    obs_head, _ = head.reset(seed=3, options=opts)
    n = len(u.preview_distances_m)
    block = u.observation_structure["route_preview"]
    assert block.stop - block.start == 2 * n * 4
    names = u.observation_names
    for c in range(4):
        assert names[block.start + 2 * n * c] == f"car{c}_route_curvature_0m_1pm"
    slices = CarSlices(u)
    a = u.simulator.alignment
    for _ in range(300):
        obs, *_ = env.step(_zero(env))
        obs_head, *_ = head.step(_zero(head))
        per_car = obs[block].reshape(4, 2 * n)
        for c in range(4):
            s = float(u.simulator.car_position_m[c]) + u.preview_distances_m
            np.testing.assert_allclose(per_car[c, :n], np.interp(s, a.s_m, a.curvature_1pm), atol=1e-6)
            np.testing.assert_allclose(per_car[c, n:], np.interp(s, a.s_m, a.roll_rad), atol=1e-6)
        np.testing.assert_array_equal(per_car[0], obs_head[h.observation_structure["route_preview"]])
        agents = slices.split_obs(obs)
        for c in range(4):
            own = [names[i] for i in slices.obs[c]]
            assert own[-1] == "speed_mps" and f"car{c}_route_cant_40m_rad" in own
            np.testing.assert_array_equal(agents[c, :-2], obs[slices.obs[c]])
    assert per_car[0, n - 1] > 1e-3 and abs(per_car[3, 0]) < 1e-9  # the head car previews the curve, the tail not yet
    with pytest.raises(ValueError, match="route_preview_at = 'tail'"):
        gym.make(ID, route_preview_at="tail")
    env.close()
    head.close()


def _climb_speed_error(**kwargs) -> float:
    """Largest |v - plan| (m/s) over 12 s from 2 950 m on the graded reference (climbing 5.5 % out
    of station C), AW3, smooth beam."""
    env = gym.make(ID, comfort_baseline="none", route="reference", window_start_m=2950.0, load_cases=["AW3"],
                   track_classes=[None], episode_duration=12.0, gradients=True, **kwargs)
    env.reset(seed=0)
    worst = 0.0
    while True:
        _, _, terminated, truncated, info = env.step(_zero(env))
        worst = max(worst, abs(info["speed_mps"] - info["planned_speed_mps"]))
        if terminated or truncated:
            break
    assert env.unwrapped.route.grade(info["head_position_m"]) == pytest.approx(0.055)
    env.close()
    return worst


def test_on_the_graded_line_the_follower_feeds_the_grade_forward(monkeypatch) -> None:
    """With ``gradients`` the train climbs the line file's grades; the speed controller, told the
    gravity force along the beam, stays within 0.06 m/s of the plan on a 5.5 % climb at crush load,
    where without it the integrator's lag leaves it more than twice as far off."""
    import monorail_env.envs.line as line_module

    fed = _climb_speed_error()
    monkeypatch.setattr(line_module, "gravity_along_mps2", lambda route, layout: None)
    unfed = _climb_speed_error()
    assert fed < 0.06 < 0.12 < unfed, (fed, unfed)


def test_gradients_are_an_option_that_pickles_and_refuses_bad_values(tmp_path) -> None:
    import pickle

    import yaml

    from monorail_env.config.loader import read_config

    level = gym.make(ID, comfort_baseline="none", episode_duration=0.2)
    level.reset(seed=3)
    assert level.unwrapped.route.vertical is None and not level.unwrapped.gradients
    graded = gym.make(ID, comfort_baseline="none", episode_duration=0.2, gradients=True)
    _, info = graded.reset(seed=3)
    u = graded.unwrapped
    assert u.gradients and u.route.vertical is not None and u.route.name.endswith("-graded")
    assert u.route.segments == level.unwrapped.route.segments  # the same plan for the same seed
    copy = pickle.loads(pickle.dumps(u))
    assert copy.gradients
    np.testing.assert_array_equal(copy.reset(seed=3)[0], u.reset(seed=3)[0])
    for env in (level, graded):
        env.close()
    with pytest.raises(ValueError, match="gradients = 'yes'"):
        gym.make(ID, gradients="yes")
    text = read_config("line", "chongqing_line3", "line")
    path = tmp_path / "flat_line.yaml"
    path.write_text(yaml.safe_dump({k: v for k, v in text.items() if k != "gradients"}))
    with pytest.raises(ValueError, match="no gradients section"):
        gym.make(ID, line=str(path), gradients=True)
