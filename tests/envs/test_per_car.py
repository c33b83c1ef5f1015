"""The per-car view: each agent's channels, actions and reward are its own car's, and they add up
to the base env's; the SB3 VecEnv of cars resets whole trains."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from monorail_env.envs.per_car import POSITION_FLAGS, CarSlices, MonorailPerCarEnv, PerCarVecEnv, per_car_policy_action


def _base(**kw):
    return gym.make("monorail_env:MonorailTrain-v1", **{"episode_duration": 0.2, **kw}).unwrapped


def test_agents_see_their_own_car_and_where_it_is():
    pz = MonorailPerCarEnv(_base())
    obs, _ = pz.reset(seed=0)
    base_obs = pz.env._observe()
    names = pz.env.observation_names
    assert pz.possible_agents == ["car0", "car1", "car2", "car3"]
    for c, agent in enumerate(pz.possible_agents):
        mine = [i for i, n in enumerate(names) if n.startswith(f"car{c}_")]
        np.testing.assert_array_equal(obs[agent][:-len(POSITION_FLAGS)], base_obs[mine])
        np.testing.assert_array_equal(obs[agent][-2:], [c == 0, c == 3])
        assert pz.observation_space(agent).shape == obs[agent].shape
    assert pz.action_space("car2").shape == (6,)


def test_agent_rewards_are_the_base_terms_per_car():
    pz = MonorailPerCarEnv(_base(d2_threshold=0.05))  # a low threshold so the D2 term is not all zeros
    pz.reset(seed=1)
    rng = np.random.default_rng(0)
    seen_d2 = False
    while pz.agents:
        actions = {a: rng.uniform(-1, 1, 6).astype(np.float32) for a in pz.agents}
        _, rewards, _, _, infos = pz.step(actions)
        info = infos["car0"]
        r = np.array([rewards[a] for a in sorted(rewards)])
        # comfort and energy average to the base terms exactly; D2: each car's worst bogie
        d2 = np.array([-((x - 0.05) / (0.8 - 0.05)) ** 2 if x > 0.05 else 0.0 for x in info["d2"]])
        comfort = r - d2 - info["reward_termination"]
        assert comfort.mean() == pytest.approx(info["reward_comfort_vertical"] + info["reward_comfort_lateral"],
                                               rel=1e-9, abs=1e-12)
        seen_d2 |= bool((d2 < 0).any())
        # the base action is the agents' actions in the base env's damper order
        joined = pz.slices.join_actions(np.stack([actions[a] for a in pz.possible_agents]))
        for c in range(4):
            idx = [i for i, n in enumerate(pz.env.action_names) if n.startswith(f"car{c}_")]
            np.testing.assert_array_equal(joined[idx], actions[f"car{c}"])
    assert seen_d2


def test_per_car_policy_action_puts_each_cars_actions_on_its_dampers():
    env = _base()
    env.reset(seed=0)
    slices = CarSlices(env)
    action = per_car_policy_action(lambda o: np.repeat(np.arange(4.0)[:, None] / 10, 6, axis=1), slices, env._observe())
    for i, name in enumerate(env.action_names):
        assert action[i] == pytest.approx(int(name[3]) / 10)


def test_vec_env_of_cars_resets_whole_trains_and_is_seeded():
    def run():
        venv = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.05)
                             for _ in range(2)])
        venv.seed(7)
        obs = venv.reset()
        assert venv.num_envs == 8 and obs.shape == (8, venv.observation_space.shape[0])
        out = []
        for _ in range(6):  # the 5-step episodes end at the 5th step and the trains reset
            obs, rew, done, infos = venv.step(np.zeros((8, 6), np.float32))
            out.append((obs.copy(), rew.copy(), done.copy()))
        return out, infos
    a, _ = run()
    b, _ = run()
    for (o1, r1, d1), (o2, r2, d2) in zip(a, b, strict=True):
        np.testing.assert_array_equal(d1, d2)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
    dones = np.array([d for _, _, d in a])
    assert dones[4].all() and not dones[:4].any() and not dones[5].any()


def test_refuses_unequal_cars_and_agent_changing_options():
    with pytest.raises(ValueError, match="same number of controlled dampers"):
        MonorailPerCarEnv(_base(controlled_dampers=["car0_front_bogie_lateral_damper"]))
    pz = MonorailPerCarEnv(_base())
    with pytest.raises(ValueError, match=r"options\['n_cars'\]: changes the agents"):
        pz.reset(options={"n_cars": 2})


def test_point_power_moves_the_comfort_term_from_the_mean_to_the_worst_point():
    from types import SimpleNamespace

    from monorail_env.envs.monorail_train import REFERENCE_WEIGHTED_MS
    from monorail_env.envs.per_car import PerCarVecEnv, car_rewards

    env = SimpleNamespace(comfort_weight_vertical=0.0, comfort_weight_lateral=1.0, d2_weight=0.0, d2_threshold=0.6,
                          energy_weight=0.0, d2_excess_weight=0.0, d2_excess_power=1.0)
    ms = np.zeros((2, 3, 2))
    ms[:, :, 1] = [[1.0, 2.0, 4.0], [3.0, 3.0, 3.0]]
    base = np.full((2, 3, 2), 1.0)
    info = {"weighted_acceleration_ms": ms, "baseline_weighted_acceleration_ms": base, "d2": np.zeros(2),
            "damper_power": np.zeros(12), "reward_termination": 0.0}
    mean = car_rewards(env, info) * REFERENCE_WEIGHTED_MS
    np.testing.assert_allclose(mean, [-(7 / 3 - 1), -(3 - 1)])
    worst = car_rewards(env, info, point_power=200.0) * REFERENCE_WEIGHTED_MS
    np.testing.assert_allclose(worst, [-(4 - 1), -(3 - 1)], rtol=0.01)
    with pytest.raises(ValueError, match="comfort_point_power"):
        PerCarVecEnv([], comfort_point_power=0.5)
    # each car's D2 above its passive twin's, at d2_excess_weight per unit (0 where it is below)
    env.comfort_weight_lateral, env.d2_excess_weight = 0.0, 2.0
    info |= {"d2": np.array([0.5, 0.2]), "baseline_d2": np.array([0.4, 0.3])}
    np.testing.assert_allclose(car_rewards(env, info), [-0.2, 0.0], atol=1e-15)
    # d2_excess_power 8: the signed difference of 8th powers, 0.8/8 * ((D2/0.8)^8 - (twin/0.8)^8) per car
    env.d2_excess_power = 8.0
    want = [-2.0 * 0.1 * ((0.5 / 0.8) ** 8 - (0.4 / 0.8) ** 8), -2.0 * 0.1 * ((0.2 / 0.8) ** 8 - (0.3 / 0.8) ** 8)]
    np.testing.assert_allclose(car_rewards(env, info), want, rtol=1e-12)
    assert want[1] > 0.0  # below the twin's earns


def test_passes_pettingzoo_parallel_api_test():
    """PettingZoo's own check, which resets with an option the env does not know ({"options": 1})."""
    test = pytest.importorskip("pettingzoo.test")
    pz = MonorailPerCarEnv(_base(episode_duration=0.1))
    with pytest.warns(UserWarning, match=r"options\['options'\]: not a reset option of the monorail env, ignored"):
        test.parallel_api_test(pz, num_cycles=30)
    assert pz.render_mode is None and pz.metadata["render_modes"] == ["rgb_array"]


def test_reset_options_reach_the_train_and_typos_are_refused():
    pz = MonorailPerCarEnv(_base())
    pz.reset(seed=0, options={"speed_kmh": 40.0})
    assert pz.env.settings.speed_kmh == 40.0
    with pytest.raises(ValueError, match=r"options\['speed_kmhh'\]: unknown reset option; did you mean 'speed_kmh'"):
        pz.reset(options={"speed_kmhh": 60.0})
    with pytest.raises(ValueError, match=r"options\['track_clas'\].*did you mean 'track_class'"):
        pz.reset(options={"track_clas": "C"})
    with pytest.raises(ValueError, match="speed_kmh"):  # a bad value of a known option: the base env's error
        pz.reset(options={"speed_kmh": 500.0})
    with pytest.raises(ValueError, match="expected a dict of reset options"):
        pz.reset(options=[("speed_kmh", 40.0)])
    with pytest.warns(UserWarning, match=r"options\['render'\]"):  # a foreign key: ignored, the rest applied
        pz.reset(options={"render": True, "load_case": "AW2"})
    assert pz.env.settings.speed_kmh == 40.0 and pz.env.settings.load_case == "AW2"


def test_supersuit_vec_env_gives_each_car_its_own_terminal_observation():
    """SuperSuit's pettingzoo_env_to_vec_env_v1, unmodified: the same rewards as the ParallelEnv with
    the same seed, and at the episode's end every car its own last observation (its position flags)."""
    ss = pytest.importorskip("supersuit")
    venv = ss.pettingzoo_env_to_vec_env_v1(MonorailPerCarEnv(_base(episode_duration=0.05)))
    pz = MonorailPerCarEnv(_base(episode_duration=0.05))
    assert venv.num_envs == 4 and venv.render_mode is None
    obs, _ = venv.reset(seed=5)
    ref, _ = pz.reset(seed=5)
    np.testing.assert_array_equal(obs, np.stack([ref[a] for a in pz.possible_agents]))
    rng = np.random.default_rng(1)
    for step in range(5):  # the 5-step episode ends at the 5th step
        act = rng.uniform(-1, 1, (4, 6)).astype(np.float32)
        obs, rew, term, trunc, infos = venv.step(act)
        ref, ref_rew, _, ref_trunc, _ = pz.step({a: act[c] for c, a in enumerate(pz.possible_agents)})
        np.testing.assert_array_equal(rew, np.array([ref_rew[a] for a in pz.possible_agents], dtype=np.float32))
        assert bool(trunc.all()) == (step == 4) == all(ref_trunc.values())
    for c, info in enumerate(infos):
        np.testing.assert_array_equal(info["terminal_observation"], ref[f"car{c}"])
        np.testing.assert_array_equal(info["terminal_observation"][-2:], [c == 0, c == 3])
    assert venv.par_env.agents == venv.par_env.possible_agents  # reset for the next episode
    venv.close()


def test_sb3_vec_env_of_cars_takes_reset_options():
    venv = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.05)])
    venv.set_options({"speed_kmh": 50.0})
    venv.reset()
    assert venv.trains[0].settings.speed_kmh == 50.0
    venv.set_options({"n_cars": 2})
    with pytest.raises(ValueError, match=r"options\['n_cars'\]: changes the agents"):
        venv.reset()
    venv.close()


def test_relative_comfort_weighs_a_per_cent_change_alike_at_every_ride_level():
    """A car 5 % worse than its twin costs the same comfort reward whether the twin rides at the
    reference level or 50 times below it (the design point against 20 km/h on class A); the level is
    the running mean of the episode so far, floored, and starts afresh on reset."""
    from types import SimpleNamespace

    from monorail_env.envs.per_car import car_rewards
    from monorail_env.envs.reward import REFERENCE_WEIGHTED_MEAN_SQUARE, RELATIVE_COMFORT_FLOOR, RelativeComfort

    env = SimpleNamespace(comfort_weight_vertical=1.0, comfort_weight_lateral=1.0, d2_weight=0.0, d2_threshold=0.6,
                          energy_weight=0.0, d2_excess_weight=0.0, d2_excess_power=1.0)

    def info(level: float) -> dict:
        twin = np.full((2, 3, 2), level * REFERENCE_WEIGHTED_MEAN_SQUARE)
        return {"weighted_acceleration_ms": 1.05 * twin, "baseline_weighted_acceleration_ms": twin,
                "d2": np.zeros(2), "damper_power": np.zeros(12), "reward_termination": 0.0}

    rewards = []
    for level in (1.0, 0.02):
        relative = RelativeComfort(n_cars=2)
        for _ in range(3):
            scale = relative.scale(info(level))
        rewards.append(car_rewards(env, info(level), comfort_scale=scale))
    np.testing.assert_allclose(rewards[0], [-0.1, -0.1], rtol=1e-12)  # 5 % on each axis, in units of the twin's level
    np.testing.assert_allclose(rewards[1], rewards[0], rtol=1e-12)
    # the absolute reward it replaces is 50 times smaller at the low level
    assert car_rewards(env, info(0.02))[0] == pytest.approx(0.02 * car_rewards(env, info(1.0))[0])
    # the running mean: steps at levels 1 and 3 divide by 2; a reset forgets them; the floor holds
    relative = RelativeComfort(n_cars=2)
    relative.scale(info(1.0))
    np.testing.assert_allclose(relative.scale(info(3.0)), 0.5)
    relative.reset()
    np.testing.assert_allclose(relative.scale(info(1e-6)), 1.0 / RELATIVE_COMFORT_FLOOR)
    assert relative.scale({"d2": np.zeros(2), "reward_termination": -1.0}) is None  # a diverged step
    with pytest.raises(ValueError, match="comfort_relative = 'yes'"):
        PerCarVecEnv([], comfort_relative="yes")


def test_relative_comfort_in_the_vec_env_divides_each_cars_comfort_by_its_twins_running_level():
    """The SB3 VecEnv of cars with ``comfort_relative``: each car's reward (vertical comfort only here)
    is the default view's times the reference over the running mean of its twin's floor-point mean
    squares, those read from a separate env stepped with the same seed and actions."""
    from monorail_env.envs.reward import REFERENCE_WEIGHTED_MEAN_SQUARE

    kwargs = {"episode_duration": 0.1, "energy_weight": 0.0, "d2_weight": 0.0, "comfort_weight_lateral": 0.0}

    def make():
        return gym.make("monorail_env:MonorailTrain-v1", **kwargs)

    plain, relative = PerCarVecEnv([make]), PerCarVecEnv([make], comfort_relative=True)
    for venv in (plain, relative):
        venv.seed(3)
        venv.reset()
    single = make().unwrapped
    single.reset(seed=3)
    slices = CarSlices(single)
    rng = np.random.default_rng(1)
    twin_sum = np.zeros(4)
    for step in range(1, 6):
        action = rng.uniform(-1, 1, (4, 6)).astype(np.float32)
        _, r_plain, _, _ = plain.step(action)
        _, r_rel, _, _ = relative.step(action)
        info = single.step(slices.join_actions(action))[4]
        twin_sum += info["baseline_weighted_acceleration_ms"][:, :, 0].mean(axis=1)
        want = r_plain.astype(float) * REFERENCE_WEIGHTED_MEAN_SQUARE / (twin_sum / step)
        np.testing.assert_allclose(r_rel, want, rtol=1e-5)  # the rewards are float32
        assert np.abs(r_plain).max() > 0.0
    for venv in (plain, relative):
        venv.close()


def test_termination_relative_drops_the_termination_term_once_the_twin_has_lifted_off():
    """``termination_relative``: from the step where the passive twin's D2 reaches lift-off (1) to its
    episode's end, the train's shared termination term leaves every car's reward; before it, after
    the episode's auto-reset and after a reset, the reward is the plain one. A diverged step keeps its
    term; an env without the twin is refused by name. The base steps are the real env's, with the
    twin's D2 and the termination term set on the way out (a real lift-off needs a long episode)."""
    from monorail_env.envs.monorail_train import LIFT_OFF_D2

    kwargs = {"episode_duration": 0.06, "comfort_weight_lateral": 0.0}  # a few steps an episode

    def make():
        return gym.make("monorail_env:MonorailTrain-v1", **kwargs)

    def with_twin_lifting_off_on(step_of: dict[str, int], venv: PerCarVecEnv, lift_step: int) -> None:
        real = venv._stepper.step

        def step(actions):
            step_of["n"] += 1
            results = real(actions)
            obs, reward, terminated, truncated, info = results[0]
            info = {**info, "reward_termination": -500.0, "baseline_d2": np.array(info["baseline_d2"])}
            if step_of["n"] == lift_step:
                info["baseline_d2"][1] = LIFT_OFF_D2
            return [(obs, reward, terminated, truncated, info), *results[1:]]

        venv._stepper.step = step

    plain, rel = PerCarVecEnv([make], comfort_relative=True), PerCarVecEnv([make], comfort_relative=True,
                                                                          termination_relative=True)
    counts = [{"n": 0}, {"n": 0}]
    for venv, count in zip((plain, rel), counts, strict=True):
        with_twin_lifting_off_on(count, venv, lift_step=2)
        venv.seed(5)
        venv.reset()
    rng = np.random.default_rng(2)
    gaps, ends = [], []
    while sum(ends) < 2:  # two episodes: the twin lifts off on the second step of the first
        action = rng.uniform(-1, 1, (4, 6)).astype(np.float32)
        _, r_plain, d_plain, _ = plain.step(action)
        _, r_rel, d_rel, _ = rel.step(action)
        np.testing.assert_array_equal(d_rel, d_plain)
        gaps.append(float(np.mean(r_rel.astype(float) - r_plain)))
        ends.append(bool(d_plain[0]))
    first_end = ends.index(True)
    assert first_end >= 2
    want = [0.0] + [500.0] * first_end + [0.0] * (len(ends) - first_end - 1)
    np.testing.assert_allclose(gaps, want, atol=1e-3)
    # a reset forgets the lift-off too
    rewards = np.array([1.0, 2.0, 3.0, 4.0])
    step = {"reward_termination": -500.0, "weighted_acceleration_ms": np.zeros((4, 3, 2))}
    rel._without_shared_termination(0, {**step, "baseline_d2": [0.2, LIFT_OFF_D2]}, rewards)
    rel.reset()
    np.testing.assert_array_equal(rel._without_shared_termination(0, {**step, "baseline_d2": [0.1, 0.1]}, rewards),
                                  rewards)
    np.testing.assert_array_equal(rel._without_shared_termination(0, {"reward_termination": -500.0}, rewards),
                                  rewards)  # a diverged step: no twin's D2, nothing measured
    with pytest.raises(ValueError, match="needs the passive twin"):
        rel._without_shared_termination(0, step, rewards)
    with pytest.raises(ValueError, match="termination_relative = 'yes'"):
        PerCarVecEnv([], termination_relative="yes")
    for venv in (plain, rel):
        venv.close()
