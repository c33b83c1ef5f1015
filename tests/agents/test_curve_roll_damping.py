"""The law's relative roll damping near curves (``classical.CURVE_ROLL_GAIN``): closed-form checks of
the force it adds (antisymmetric across each bogie, none for bounce, none on the lateral dampers,
dissipative), that it is off on a straight beam, and its input errors; and the roll skyhook's scale
near curves (``classical.CURVE_ROLL_SKYHOOK_SCALE``) against the law with ``c_roll`` scaled instead."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.agents.classical import (
    CURVE_ROLL_GAIN,
    CURVE_ROLL_SKYHOOK_SCALE,
    REQUIRED_ENV_KWARGS,
    ClassicalPolicy,
    load_gains,
)
from monorail_env.names import parse_damper_name

ROLL_NSPM = 3.6e4


def _gains(roll_nspm: float | None) -> dict[str, dict[str, float]]:
    gains = load_gains()["modal_skyhook"]
    if roll_nspm is None:
        gains["vertical"].pop(CURVE_ROLL_GAIN, None)
    else:
        gains["vertical"][CURVE_ROLL_GAIN] = roll_nspm
    return gains


@pytest.fixture(scope="module")
def curve_env():
    """The R100 route on a smooth beam, stepped passively until every car is inside the arc (the
    curve weight is 1 there)."""
    e = gym.make("monorail_env:MonorailCurve-v0", track_class=None, max_episode_steps=-1, **REQUIRED_ENV_KWARGS)
    obs, _ = e.reset(seed=0)
    sim = e.unwrapped.simulator
    arc_from = sim.alignment.segment_start_m[2]
    from monorail_env.physics.kernel import CO_S

    zero = np.zeros(e.action_space.shape, np.float32)
    x = sim.floor_point_offsets_m()[:, :, 0]
    while np.min(sim.outputs["car_out"][:, CO_S] + x.min(axis=1)) < arc_from + 20.0:
        obs, *_ = e.step(zero)
    yield e, obs
    e.close()


def _forces_with_and_without(env, obs, v_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The law's desired force with the roll term and without it, for ``obs`` with the dampers'
    extension rates set to ``v_rel``, after both policies have read the same observations for 10 s
    (their curve weights settled), and the weight."""
    u = env.unwrapped
    obs = np.array(obs, dtype=float)
    obs[u.observation_structure["damper_velocity"]] = v_rel
    with_roll = ClassicalPolicy(env, "modal_skyhook", gains=_gains(ROLL_NSPM))
    without = ClassicalPolicy(env, "modal_skyhook", gains=_gains(None))
    for _ in range(int(10.0 / u.dt)):
        f_roll, f_plain = with_roll.desired_force(obs), without.desired_force(obs)
    return f_roll, f_plain, with_roll._curve_weight


def _pairs(env) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of the left vertical dampers, their right partners, and the lateral dampers."""
    names = env.unwrapped.action_names
    parsed = [parse_damper_name(n) for n in names]
    left = [i for i, d in enumerate(parsed) if d.kind == "vertical" and d.side == "l"]
    right = [names.index(names[i][:-1] + "r") for i in left]
    lateral = [i for i, d in enumerate(parsed) if d.kind == "lateral"]
    return np.array(left), np.array(right), np.array(lateral)


def test_pure_roll_gets_the_relative_damping_force_and_bounce_none(curve_env):
    """Left dampers extending at +v and right ones compressing at -v (the body rolling on its bogie):
    each vertical damper gets -w c v more (its share of -w c (v - v_pair) / 2); every damper of the
    pair moving alike (bounce) gets nothing more; the lateral dampers never do."""
    env, obs = curve_env
    left, right, lateral = _pairs(env)
    n = env.action_space.shape[0]
    v = 0.02
    roll = np.zeros(n)
    roll[left], roll[right] = v, -v
    f_roll, f_plain, w = _forces_with_and_without(env, obs, roll)
    car = np.array([parse_damper_name(name).car for name in env.unwrapped.action_names])
    assert np.all(w > 0.999)  # inside the arc
    np.testing.assert_allclose((f_roll - f_plain)[left], -w[car[left]] * ROLL_NSPM * v, rtol=1e-9)
    np.testing.assert_allclose((f_roll - f_plain)[right], +w[car[right]] * ROLL_NSPM * v, rtol=1e-9)
    np.testing.assert_array_equal((f_roll - f_plain)[lateral], 0.0)

    bounce = np.full(n, v)
    f_roll, f_plain, _ = _forces_with_and_without(env, obs, bounce)
    np.testing.assert_array_equal(f_roll, f_plain)


def test_the_added_force_takes_energy_out_of_each_pair(curve_env):
    """For any extension rates the added forces' power, sum of F v, is -w c (v_l - v_r)^2 / 2 <= 0 on
    each pair: the term asks a bogie's two dampers together for no energy (one of them alone may be
    asked to push, which a semi-active damper answers with its off-state force)."""
    env, obs = curve_env
    left, right, _ = _pairs(env)
    v_rel = np.random.default_rng(7).normal(0.0, 0.03, env.action_space.shape[0])
    f_roll, f_plain, w = _forces_with_and_without(env, obs, v_rel)
    car = np.array([parse_damper_name(name).car for name in env.unwrapped.action_names])
    added = (f_roll - f_plain) * v_rel
    pair_power = added[left] + added[right]
    expected = -w[car[left]] * ROLL_NSPM * (v_rel[left] - v_rel[right]) ** 2 / 2.0
    assert np.all(pair_power < 0.0)
    np.testing.assert_allclose(pair_power, expected, rtol=1e-9)


def test_the_term_is_off_on_a_straight_beam():
    """No curvature or cant anywhere: the curve weight stays 0 and the commands are bit for bit the
    law's without the term."""
    e = gym.make("monorail_env:MonorailTrain-v0", track_class="B", episode_duration=2.0, max_episode_steps=-1,
                 **REQUIRED_ENV_KWARGS)
    obs, _ = e.reset(seed=5)
    with_roll = ClassicalPolicy(e, "modal_skyhook", gains=_gains(ROLL_NSPM))
    without = ClassicalPolicy(e, "modal_skyhook", gains=_gains(None))
    for _ in range(100):
        a = with_roll.predict(obs)[0]
        np.testing.assert_array_equal(a, without.predict(obs)[0])
        obs, *_ = e.step(a)
    e.close()


def test_each_vertical_damper_is_paired_with_the_other_side_of_its_bogie(curve_env):
    env, _ = curve_env
    policy = ClassicalPolicy(env, "modal_skyhook", gains=_gains(ROLL_NSPM))
    names = env.unwrapped.action_names
    for i, name in enumerate(names):
        d = parse_damper_name(name)
        if d.kind == "lateral":
            assert policy._roll_pair[i] == -1
            continue
        partner = parse_damper_name(names[policy._roll_pair[i]])
        assert (partner.car, partner.bogie, partner.kind) == (d.car, d.bogie, d.kind) and partner.side != d.side


@pytest.mark.parametrize(("group", "value", "match"), [
    ("vertical", -1.0, r"vertical\.curve_relative_roll_Nspm = -1\.0: must be a finite number >= 0"),
    ("vertical", float("nan"), r"vertical\.curve_relative_roll_Nspm = nan: must be a finite number >= 0"),
    ("vertical", float("inf"), r"vertical\.curve_relative_roll_Nspm = inf: must be a finite number >= 0"),
    ("lateral", 1.0e4, r"lateral\.curve_relative_roll_Nspm: a vertical-group gain"),
])
def test_bad_roll_gains_are_named(curve_env, group, value, match):
    env, _ = curve_env
    gains = _gains(None)
    gains[group][CURVE_ROLL_GAIN] = value
    with pytest.raises(ValueError, match=match):
        ClassicalPolicy(env, "modal_skyhook", gains=gains)


def test_a_vertical_damper_without_its_partner_is_refused():
    """Only the left vertical dampers controlled: the term has no partner velocity to use."""
    e = gym.make("monorail_env:MonorailSingleCar-v0", track_class=None, episode_duration=1.0, max_episode_steps=-1,
                 controlled_dampers=["car0_front_bogie_vertical_damper_l", "car0_rear_bogie_vertical_damper_l"],
                 **REQUIRED_ENV_KWARGS)
    e.reset(seed=0)
    with pytest.raises(ValueError, match="'car0_front_bogie_vertical_damper_l' needs its partner on the other side"):
        ClassicalPolicy(e, "modal_skyhook", gains=_gains(ROLL_NSPM))
    ClassicalPolicy(e, "modal_skyhook", gains=_gains(None))  # without the term the same env is fine
    e.close()


def _plain_gains(**vertical: float) -> dict[str, dict[str, float]]:
    """The shipped gains without the relative roll term (so that only the roll skyhook differs), with
    ``vertical`` set."""
    gains = _gains(None)
    gains["vertical"].pop(CURVE_ROLL_SKYHOOK_SCALE, None)
    gains["vertical"].update(vertical)
    return gains


def test_the_roll_skyhook_scale_is_c_roll_scaled_in_the_curve_and_nothing_off_it():
    """Three laws read the same observations through the R100 route's entry: the scale 0.5, c_roll
    halved, and the plain law. Before the curve weight rises the first is bit for bit the plain law;
    where it is 1 on every car (to 1e-6), it gives the halved law's forces (and those differ from the plain
    law's on the vertical dampers: the roll skyhook acts there); the lateral dampers never change."""
    e = gym.make("monorail_env:MonorailCurve-v0", track_class="A", max_episode_steps=-1, **REQUIRED_ENV_KWARGS)
    obs, _ = e.reset(seed=3)
    c_roll = load_gains()["modal_skyhook"]["vertical"]["c_roll"]
    scaled = ClassicalPolicy(e, "modal_skyhook", gains=_plain_gains(**{CURVE_ROLL_SKYHOOK_SCALE: 0.5}))
    halved = ClassicalPolicy(e, "modal_skyhook", gains=_plain_gains(c_roll=0.5 * c_roll))
    plain = ClassicalPolicy(e, "modal_skyhook", gains=_plain_gains())
    _, _, lateral = _pairs(e)
    vertical = np.setdiff1d(np.arange(e.action_space.shape[0]), lateral)
    off_curve = in_curve = 0
    largest_roll_share = 0.0
    zero = np.zeros(e.action_space.shape, np.float32)
    for _ in range(int(30.0 / e.unwrapped.dt)):
        f_scaled, f_halved, f_plain = (p.desired_force(obs) for p in (scaled, halved, plain))
        w = scaled._curve_weight
        np.testing.assert_array_equal(f_scaled[lateral], f_plain[lateral])
        if np.all(w == 0.0):
            np.testing.assert_array_equal(f_scaled, f_plain)
            off_curve += 1
        elif np.all(w > 1.0 - 1e-6):  # (1 - w) / 2 of the roll share left: under 0.01 N
            np.testing.assert_allclose(f_scaled, f_halved, rtol=0.0, atol=0.01)
            largest_roll_share = max(largest_roll_share, float(np.max(np.abs(f_plain - f_halved)[vertical])))
            in_curve += 1
        obs, *_ = e.step(zero)
    e.close()
    assert off_curve > 50 and in_curve > 50
    assert largest_roll_share > 10.0  # N: the comparison in the curve is not of zeros


@pytest.mark.parametrize(("group", "value", "match"), [
    ("vertical", -0.1, r"vertical\.curve_roll_skyhook_scale = -0\.1: must be a number from 0 to 1"),
    ("vertical", 1.5, r"vertical\.curve_roll_skyhook_scale = 1\.5: must be a number from 0 to 1"),
    ("vertical", float("nan"), r"vertical\.curve_roll_skyhook_scale = nan: must be a number from 0 to 1"),
    ("vertical", "5e-1", r"vertical\.curve_roll_skyhook_scale = '5e-1': must be a number from 0 to 1"),
    ("vertical", True, r"vertical\.curve_roll_skyhook_scale = True: must be a number from 0 to 1"),
    ("lateral", 0.5, r"lateral\.curve_roll_skyhook_scale: a vertical-group gain"),
])
def test_bad_roll_skyhook_scales_are_named(curve_env, group, value, match):
    env, _ = curve_env
    gains = _plain_gains()
    gains[group][CURVE_ROLL_SKYHOOK_SCALE] = value
    with pytest.raises(ValueError, match=match):
        ClassicalPolicy(env, "modal_skyhook", gains=gains)


def test_the_roll_skyhook_scale_is_refused_by_a_law_without_c_roll(curve_env):
    env, _ = curve_env
    gains = load_gains()["skyhook"]
    gains["vertical"][CURVE_ROLL_SKYHOOK_SCALE] = 0.5
    with pytest.raises(ValueError, match=r"skyhook\.vertical\.curve_roll_skyhook_scale: only modal_skyhook"):
        ClassicalPolicy(env, "skyhook", gains=gains)
