"""The compiled per-step statistics: D1/D2 against ``metrics.overturning_coefficient``, the action's
clip and the observation against the numpy expressions they replace."""

from __future__ import annotations

import ast
import inspect
from enum import auto

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.envs import step_statistics
from monorail_env.envs.step_statistics import (
    OBSERVATION_BLOCKS,
    ObservationBlock,
    _Positional,
    bogie_safety,
    clip_finite_action,
)
from monorail_env.metrics import overturning_coefficient


def test_bogie_values_car_values_and_maxima_match_the_metrics_function():
    rng = np.random.default_rng(3)
    n_cars, n_bogies = 3, 6
    radial = rng.uniform(0.0, 40e3, 60)
    rows = rng.permutation(60)
    run_l, run_r = rows[:12].reshape(6, 2), rows[12:24].reshape(6, 2)
    stab_l, stab_r = rows[24:30], rows[30:36]
    radial[stab_l[4]] = radial[stab_r[4]] = 0.0  # a bogie whose stabilizing tyres both left the beam
    radial[stab_l[1]] = 0.0  # one side unloaded: D2 = 1
    d1_b, d2_b, d1, d2 = (np.full(n, np.nan) for n in (n_bogies, n_bogies, n_cars, n_cars))
    d1_max, d2_max = np.full(n_cars, 0.2), np.full(n_cars, 0.2)
    worst = bogie_safety(radial, run_l, run_r, stab_l, stab_r, d1_b, d2_b, d1, d2, d1_max, d2_max)
    want_d1 = overturning_coefficient(radial[run_l].sum(axis=1), radial[run_r].sum(axis=1))
    want_d2 = overturning_coefficient(radial[stab_l], radial[stab_r])
    np.testing.assert_allclose(d1_b, want_d1, rtol=1e-15)
    np.testing.assert_allclose(d2_b, want_d2, rtol=1e-15)
    assert d2_b[4] == 1.0 and d2_b[1] == 1.0 and worst == 1  # the first of the tied largest
    np.testing.assert_array_equal(d1, want_d1.reshape(-1, 2).max(axis=1))
    np.testing.assert_array_equal(d2, want_d2.reshape(-1, 2).max(axis=1))
    np.testing.assert_array_equal(d2_max, np.maximum(0.2, d2))
    np.testing.assert_array_equal(d1_max, np.maximum(0.2, d1))


def test_action_clip_is_numpys_clip_and_refuses_non_finite_values():
    rng = np.random.default_rng(5)
    for dtype in (np.float64, np.float32):
        action = (3.0 * rng.standard_normal(24)).astype(dtype)
        action[:3] = [-0.0, 1.0, -1.0]
        out = np.full(24, np.nan)
        assert clip_finite_action(action, out)
        np.testing.assert_array_equal(out, np.clip(action.astype(np.float64), -1.0, 1.0))
        assert np.signbit(out[0])  # -0.0 kept, as np.clip keeps it
        for bad in (np.nan, np.inf):
            action[7] = bad
            out[:] = 0.5
            assert not clip_finite_action(action, out)
            assert (out == 0.5).all()  # untouched: the env's checks then name the element


def _numpy_observation(env) -> np.ndarray:
    """0.5.1's ``_observe``: one numpy expression per block (noise off), for the blocks the env has."""
    sim = env._sim
    lin, ang = sim.measure_accelerations()
    radial = sim.tyre_radial_force_N
    left, right = np.maximum(radial[env._stab_l], 0.0), np.maximum(radial[env._stab_r], 0.0)
    total = left + right
    blocks = {
        "floor_acceleration": lambda: lin[:, :, 2:0:-1].ravel(),
        "angular_acceleration": lambda: ang.ravel(),
        "damper_velocity": lambda: sim.damper_velocity_mps[env._ctrl_idx],
        "damper_stroke": lambda: sim.damper_stroke_m[env._ctrl_idx],
        "previous_action": lambda: env._action,
        "speed": lambda: sim.car_speed_mps.mean(),
        "floor_velocity_estimate": lambda: sim.floor_velocity_estimate().ravel(),
        "angular_velocity": lambda: sim.data.qvel[sim.car_body_dofs[:, None] + np.arange(3, 6)].ravel(),  # body frame
        "stabilizing_imbalance": lambda: np.divide(left - right, total, out=np.zeros_like(total), where=total > 0.0),
    }
    obs = np.zeros_like(env._obs)
    for name, where in env.observation_structure.items():
        obs[where] = blocks[name]()
    return obs


def test_every_observation_block_is_the_numpy_expressions_bit_for_bit():
    env = gym.make("monorail_env:MonorailTrain-v1", observe_speed=True, observe_stabilizing_imbalance=True,
                   n_cars=3).unwrapped
    env.reset(seed=2)
    assert set(env.observation_structure) == set(OBSERVATION_BLOCKS)
    # the env lays its blocks out in the order of its own list; the compiled code's names must agree
    assert tuple(env.observation_structure) == OBSERVATION_BLOCKS
    for name, where in env.observation_structure.items():
        assert env._obs_starts[ObservationBlock[name.upper()]] == where.start, name
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        got = env._observe()
        np.testing.assert_array_equal(got, _numpy_observation(env))
        assert np.count_nonzero(got) > 0.9 * got.size  # every block is written (a missed one stays 0)


def test_observation_block_names_are_their_positions_derived_not_numbered_by_hand():
    """``ObservationBlock.X`` is entry "x" of ``OBSERVATION_BLOCKS`` and its position; a block added
    in the middle moves every later name with it (no value is written by hand)."""
    assert OBSERVATION_BLOCKS == tuple(b.name.lower() for b in ObservationBlock)
    assert [int(b) for b in ObservationBlock] == list(range(len(OBSERVATION_BLOCKS)))
    assert [OBSERVATION_BLOCKS.index(b.name.lower()) for b in ObservationBlock] == [int(b) for b in ObservationBlock]

    class Inserted(_Positional):  # the same base, one block put in before the second
        FLOOR_ACCELERATION = auto()
        NEW_BLOCK = auto()
        ANGULAR_ACCELERATION = auto()

    assert [int(b) for b in Inserted] == [0, 1, 2] and Inserted.ANGULAR_ACCELERATION == 2


def test_compiled_code_reads_the_observation_starts_by_name_only():
    """Every ``starts[...]`` in step_statistics' functions that take the observation's ``starts`` is
    ``starts[ObservationBlock.X]``: a literal position would silently read the wrong block once one is
    added before it."""
    tree = ast.parse(inspect.getsource(step_statistics))
    readers = [f for f in ast.walk(tree) if isinstance(f, ast.FunctionDef) and "starts" in [a.arg for a in f.args.args]]
    assert {f.name for f in readers} >= {"fill_observation", "end_of_step"}
    n_reads = 0
    for f in readers:
        for node in ast.walk(f):
            if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id == "starts":
                index = node.slice
                assert (isinstance(index, ast.Attribute) and isinstance(index.value, ast.Name)
                        and index.value.id == "ObservationBlock" and index.attr in ObservationBlock.__members__), \
                    f"{f.name} line {node.lineno}: starts[{ast.unparse(index)}]"
                n_reads += 1
    assert n_reads == len(ObservationBlock)  # each block's start read once (speed's in end_of_step)


def test_minimal_info_holds_the_reward_terms_and_the_end_with_the_full_infos_values():
    """``info_level="minimal"`` changes only what ``info`` holds: the same observations, rewards,
    ends and reward terms as the full info, step for step, and the episode's summary at its end."""
    kw = {"episode_duration": 0.3}
    full = gym.make("monorail_env:MonorailTrain-v1", **kw)
    minimal = gym.make("monorail_env:MonorailTrain-v1", info_level="minimal", **kw)
    full.reset(seed=3)
    minimal.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(30):
        action = rng.uniform(-1, 1, full.action_space.shape).astype(np.float32)
        a, b = full.step(action), minimal.step(action)
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        info_full, info_min = a[4], b[4]
        assert set(info_min) <= set(info_full)
        want = {k for k in info_full if k.startswith("reward_")} | {"cost", "time_s"}
        ended = a[2] or a[3]
        if ended:
            want |= {"episode_summary"} | {k for k in info_full if k.endswith("_reason")}
        assert set(info_min) == want
        for k in want:
            assert info_min[k] == info_full[k], k
        if ended:
            break
    assert ended
    with pytest.raises(ValueError, match=r"info_level = 'some': allowed values are \['full', 'minimal'\]"):
        gym.make("monorail_env:MonorailTrain-v1", info_level="some")


def test_the_per_car_view_refuses_the_minimal_info():
    from monorail_env.envs.per_car import MonorailPerCarEnv

    with pytest.raises(ValueError, match="info_level = 'minimal': the per-car view reads"):
        MonorailPerCarEnv("MonorailTrain-v1", info_level="minimal")


def test_actions_of_any_float_byte_order_and_width_give_the_native_result():
    env = gym.make("monorail_env:MonorailSingleCar-v0").unwrapped
    env.reset(seed=0)
    action = np.linspace(-1.5, 1.5, env.action_space.shape[0])
    want = env._validate_action(action).copy()
    for dtype in (">f8", ">f4", "<f4", np.float16, np.longdouble):
        np.testing.assert_array_equal(env._validate_action(action.astype(dtype)), want.astype(dtype).astype(float))


def test_d2_excess_on_floats_is_its_value_on_arrays():
    from monorail_env.envs.monorail_train import d2_excess

    rng = np.random.default_rng(1)
    d2, twin = rng.uniform(0, 1, 2000), rng.uniform(0, 1, 2000)
    for power in (1.0, 2.0, 8.0):
        arrays = d2_excess(d2, twin, power)
        assert [float(d2_excess(float(a), float(b), power)) for a, b in zip(d2, twin, strict=True)] == arrays.tolist()


#: The compiled sums add in turn where numpy adds pairwise: a sum of n terms then differs by at most
#: about n * 2.2e-16 of the sum of their magnitudes (n <= 24 here: the controlled dampers); held to 1e-14.
SUM_TOLERANCE = 1e-14


def _assert_sum_close(got: float, scale: float, want: float, magnitudes: np.ndarray) -> None:
    """``got == scale * want`` up to the rounding of adding ``magnitudes``' terms in another order."""
    assert abs(got - scale * want) <= SUM_TOLERANCE * abs(scale) * float(np.abs(magnitudes).sum()), (got, scale * want)


@pytest.mark.parametrize("env_id", ["MonorailTrain-v0", "MonorailTrain-v1"])
def test_a_steps_compiled_reads_are_the_numpy_expressions(env_id):
    """``end_of_step`` (one compiled call per step) against the numpy expressions of 0.5.4's env
    step, recomputed from the env's state after each step: the observation, the mean speed (three
    cars: numpy adds them in turn too) and the episode's mean-square sum bit for bit, the reward
    terms (the passive twin's mean squares subtracted in v1) to SUM_TOLERANCE (numpy's sums are
    pairwise) and each bogie's D2; then again after a reset that rebuilds the simulator (other arrays)."""
    from monorail_env.envs.monorail_train import REFERENCE_DAMPER_POWER_W, REFERENCE_WEIGHTED_MS, d2_penalty

    env = gym.make(f"monorail_env:{env_id}", observe_speed=True, observe_stabilizing_imbalance=True,
                   n_cars=3).unwrapped
    rng = np.random.default_rng(4)
    for options in (None, {"n_cars": 2}):
        env.reset(seed=5, options=options)
        sim = env._sim
        ms_total = np.zeros_like(env._mean_square_sum)
        for _ in range(6):
            obs, reward, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            np.testing.assert_array_equal(obs, _numpy_observation(env))
            ms = info["weighted_acceleration_ms"]
            excess = ms - info["baseline_weighted_acceleration_ms"] if env_id.endswith("v1") else ms
            n_ch = ms.shape[0] * ms.shape[1]
            for k, term, weight in ((0, "reward_comfort_vertical", env.comfort_weight_vertical),
                                    (1, "reward_comfort_lateral", env.comfort_weight_lateral)):
                _assert_sum_close(info[term], -weight / n_ch / REFERENCE_WEIGHTED_MS, float(excess[:, :, k].sum()),
                                  excess[:, :, k])
            power = sim.damper_power_W[env._ctrl_idx]
            _assert_sum_close(info["reward_energy"], -env.energy_weight / (len(power) * REFERENCE_DAMPER_POWER_W),
                              float(power.sum()), power)
            speed = sim.car_speed_mps
            assert info["speed_mps"] == float(speed.sum()) / len(speed)
            ms_total += ms
            np.testing.assert_array_equal(env._mean_square_sum, ms_total)
            radial = sim.tyre_radial_force_N
            d2_b = overturning_coefficient(radial[env._stab_l], radial[env._stab_r])
            np.testing.assert_allclose(env._d2_b, d2_b, rtol=1e-15)
            if env_id.endswith("v0"):  # no twin: the D2 term is the penalty of the worst bogie alone
                assert info["reward_d2"] == -env.d2_weight * d2_penalty(float(env._d2_b.max()), env.d2_threshold)
        assert sim.scenario.n_cars == (2 if options else 3)


def test_a_non_finite_sensor_reading_ends_the_episode_before_the_safety_statistics():
    from monorail_env.physics.kernel import ACC_SUM, F_SPERLING_VERTICAL, N_FILTERS

    env = gym.make("monorail_env:MonorailTrain-v0").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    d2_max = env._d2_max.copy()
    env._step_begin(np.zeros(env.action_space.shape, dtype=np.float32))
    env._step_physics()
    env._sim.weighted_acc_accum[N_FILTERS + F_SPERLING_VERTICAL, ACC_SUM] = np.nan  # the head car's 2nd point
    env._sim.outputs["tyre_out"][:] *= 0.0  # would move the D2 maxima if they were updated
    obs, _, terminated, truncated, info = env._step_end()
    assert terminated and not truncated
    assert info["termination_reason"].startswith("simulation diverged: a sensor reading became non-finite")
    assert np.isfinite(obs).all() and not obs.any()
    np.testing.assert_array_equal(env._d2_max, d2_max)
