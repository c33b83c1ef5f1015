"""MonorailLine-v1's fast reset (envs/line.py ``_reuse_simulators``): the train and the twin kept and
re-posed across windows of one route, new ones built without the constructor's settle, give the
same episodes bit for bit as the former path (both rebuilt at every window, settled twice)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401  (registers the ids)

ID = "monorail_env:MonorailLine-v1"
STEPS = 40


def _episodes(env: gym.Env, resets: list[tuple[int, dict[str, Any] | None]], actions: np.ndarray
              ) -> list[tuple[np.ndarray, list[float], dict[str, Any]]]:
    out = []
    for seed, options in resets:
        obs, info = env.reset(seed=seed, options=options)
        rows, rewards = [obs], []
        for action in actions:
            obs, reward, terminated, truncated, _ = env.step(action)
            rows.append(obs)
            rewards.append(float(reward))
            assert not (terminated or truncated)
        out.append((np.array(rows), rewards, {k: info[k] for k in ("route_seed", "window_start_m", "load_case",
                                                                   "track_class", "irregularity_seed")}))
    return out


@pytest.mark.parametrize("options", [{"route_seed": 5, "load_cases": ["AW2"]}, None],
                         ids=["one-route-one-load", "a-route-and-a-load-per-reset"])
def test_the_fast_reset_gives_the_former_episodes_bit_for_bit(options: dict[str, Any] | None) -> None:
    """Several resets of one env (new windows of one route and load, where the simulators are kept and
    re-posed; or a new route and a drawn load each time, where kept pairs are moved to the new route
    and handed back for their load case), against the former path in another env: the same
    observations and rewards."""
    fast, old = gym.make(ID), gym.make(ID)
    old.unwrapped._reuse_simulators = False
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (STEPS, *fast.action_space.shape)).astype(np.float32)
    resets = [(11, options)] + [(seed, None) for seed in range(12, 12 + (2 if options else 7))]
    built: set[int] = set()
    u = fast.unwrapped
    original = u._new_simulator

    def counting(*args: Any) -> Any:
        sim = original(*args)
        built.add(id(sim))
        return sim

    u._new_simulator = counting
    got = _episodes(fast, resets[:1], actions)
    first_built = set(built)  # the constructor's pair is AW0's, for the first of load_cases
    got += _episodes(fast, resets[1:], actions)
    want = _episodes(old, resets, actions)
    for (obs, rew, info), (obs0, rew0, info0) in zip(got, want, strict=True):
        assert info == info0
        np.testing.assert_array_equal(obs, obs0)
        assert rew == rew0
    if options is not None:  # the windows differ, the route and load do not: the simulators were kept
        assert len({info["window_start_m"] for _, _, info in got}) == 3
        assert built == first_built  # the first reset's pair served every later episode
    else:  # a route per reset; the loads drawn: at most a pair per load case was ever built
        loads = [info["load_case"] for _, _, info in got]
        assert len(set(loads)) < len(loads)  # a load case came back: a kept pair was handed back
        assert len(built) <= 2 * len(set(loads) - {"AW0"})  # the constructor built AW0's
    fast.close()
    old.close()


def test_kept_simulators_are_re_posed_not_rebuilt_and_match_a_fresh_env() -> None:
    """On a fixed route and load the train and the twin stay the same objects across windows, and an
    episode after another equals that of a fresh env reset with the same seed and window."""
    options = {"route_seed": 5, "load_cases": ["AW1"], "track_classes": ["B"]}
    env = gym.make(ID)
    u = env.unwrapped
    env.reset(seed=1, options=options)
    sim, twin = u._sim, u._twin
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    for _ in range(STEPS):
        env.step(action)
    _, info = env.reset(seed=2)
    assert u._sim is sim and u._twin is twin
    assert sim.start_s_m == twin.start_s_m == info["window_start_m"]
    fresh = gym.make(ID)
    fresh.unwrapped._reuse_simulators = False
    _, info0 = fresh.reset(seed=2, options=options)
    assert info0["window_start_m"] == info["window_start_m"]
    for _ in range(STEPS):
        a, ra, *_ = env.step(action)
        b, rb, *_ = fresh.step(action)
        np.testing.assert_array_equal(a, b)
        assert ra == rb
    env.close()
    fresh.close()


def test_a_new_route_with_the_same_window_start_runs_on_that_route() -> None:
    """Generated routes share a name; the route seed tells them apart (a window start fixed on two
    routes must not run the second episode on the first route's beam)."""
    env = gym.make(ID, comfort_baseline="none")
    u = env.unwrapped
    ok = []
    for seed in (1, 2):
        env.reset(seed=0, options={"route_seed": seed, "window_start_m": None})
        profile = u.speed_profile
        ok.append(u._window_candidates(profile, 0.0))
    start = float(max(ok[0][0], ok[1][0]))
    for seed in (1, 2):
        env.reset(seed=0, options={"route_seed": seed, "window_start_m": start})
        want = u.route.sample(u.simulator.scenario.track.sample_spacing_m)
        np.testing.assert_array_equal(u.simulator.alignment.curvature_1pm, want.curvature_1pm)
        assert u.simulator.start_s_m == start
    env.close()


def test_the_per_step_lookups_equal_the_former_numpy_formulas_exactly() -> None:
    """The step's route preview, planned speed and feedforward lookups (precomputed arrays, one
    segment lookup for both preview rows, a list bisection) against the formulas they replace, on
    positions that include every node and segment boundary, the route's ends and beyond them."""
    from monorail_env.physics.speed_reference import ProfileFollower
    from monorail_env.track.route import load_line

    route = load_line().generate(3)
    profile = route.speed_profile(60.0)
    starts = route.segment_start_m
    rng = np.random.default_rng(1)
    s = np.concatenate([starts, profile.s_m, rng.uniform(-50.0, route.length_m + 50.0, 2000), [-1.0, 1e9]])
    idx = np.clip(np.searchsorted(starts, np.clip(s, 0.0, route.length_m), side="right") - 1, 0,
                  len(route.segments) - 1)
    f = (np.clip(s, 0.0, route.length_m) - starts[idx]) / np.array([g.length_m for g in route.segments])[idx]
    k0 = np.array([g.curvature_start_1pm for g in route.segments])
    k1 = np.array([g.curvature_end_1pm for g in route.segments])
    ends = route._roll_ends  # the segments' signed roll at their ends (track.route._signed_roll)
    curvature, roll = (np.array(x) for x in route.preview(s))
    np.testing.assert_array_equal(curvature, k0[idx] + (k1[idx] - k0[idx]) * f)
    np.testing.assert_array_equal(roll, ends[idx, 0] + (ends[idx, 1] - ends[idx, 0]) * f)
    np.testing.assert_array_equal(route.curvature_1pm(s), curvature)
    np.testing.assert_array_equal(route.roll_rad(s), roll)
    follower = ProfileFollower(profile, 25e3, 5e4, 1e4)
    acc = 0.5 * np.diff(profile.v_mps ** 2) / np.diff(profile.s_m)
    for x in s[::7]:
        i = int(np.clip(np.searchsorted(profile.s_m, x, side="right") - 1, 0, len(acc) - 1))
        assert follower.acceleration_mps2(float(x)) == float(acc[i])
        assert profile.speed_mps(float(x)) == float(np.sqrt(np.interp(x, profile.s_m, profile.v_mps ** 2)))


def test_a_simulator_moved_to_another_route_runs_as_one_built_there() -> None:
    """TrainSimulator.set_alignment (another route's beam, a start on it) then reset gives the state of
    a simulator built on that route at that start, bit for bit; bad starts and a track-built
    simulator are refused, naming the parameter."""
    import dataclasses

    from monorail_env.physics.simulator import TrainSimulator

    env = gym.make(ID, comfort_baseline="none")
    u = env.unwrapped
    env.reset(seed=0, options={"route_seed": 1, "load_cases": ["AW1"]})
    start_a = u.simulator.start_s_m
    scenario, vehicle = u.simulator.scenario, u.simulator.vehicle
    env.reset(seed=0, options={"route_seed": 2})
    start_b = u.simulator.start_s_m
    ds = scenario.track.sample_spacing_m
    other = u._line.generate(1).sample(ds)
    here = u.route.sample(ds)
    moved = TrainSimulator(scenario, vehicle, alignment=other, settle=False)
    assert moved.start_s_m == start_a
    moved.set_alignment(here, start_b)
    built = TrainSimulator(dataclasses.replace(scenario, start_position_m=start_b), vehicle, alignment=here)
    for sim in (moved, built):
        sim.reset(seed=7)
        sim.step(300)
    np.testing.assert_array_equal(moved.data.qpos, built.data.qpos)
    np.testing.assert_array_equal(moved.data.qvel, built.data.qvel)
    with pytest.raises(ValueError, match="start_position_m = 1.0"):
        moved.set_start_position_m(1.0)
    with pytest.raises(ValueError, match="start_position_m = 10000000.0"):
        moved.set_alignment(other, 1e7)
    assert moved.alignment is here  # a refused move leaves it where it was
    with pytest.raises(ValueError, match="set_alignment"):
        TrainSimulator(settle=False).set_alignment(here, start_b)
    env.close()


def test_window_candidates_are_the_starts_a_reset_draws_from() -> None:
    """Every start a reset draws lies on the candidates it reports, and each end of them is a start a
    reset accepts (just before the first one it refuses)."""
    env = gym.make(ID, route="reference", comfort_baseline="none")
    u = env.unwrapped
    env.reset(seed=0)
    candidates = u.window_candidates_m()
    assert candidates.size > 10 and np.all(np.diff(candidates) > 0)
    for seed in (1, 2, 3):
        _, info = env.reset(seed=seed)
        assert info["window_start_m"] in candidates
    for start in (float(candidates[0]), float(candidates[-1])):
        assert env.reset(seed=0, options={"window_start_m": start})[1]["window_start_m"] == start
    with pytest.raises(ValueError, match="window_start_m"):
        env.reset(seed=0, options={"window_start_m": float(candidates[0]) - 1.0})
    env.close()
