"""``MonorailTrackPreviewEnv``: a straight or curve id's env with the line's observations, on the same
beams and dynamics as the id's own env."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.route_observations import MonorailTrackPreviewEnv

CURVE = {**ENV_SPECS["MonorailCurve-v1"], "episode_duration": 3.0, "load_case": "AW3"}
AHEAD_M = (0.0, 60.0, 120.0)  # far enough ahead that the first 250 steps see the transition


def test_the_curve_with_the_line_observations_is_the_curve_plus_the_preview():
    """Under the same actions the base observation, reward and D2 equal MonorailCurve-v1's bit for
    bit; the added blocks are the cars' masses and the alignment's curvature and cant ahead of each
    car (np.interp of the sampled alignment, computed here), and the observation names are the line's."""
    plain = gym.make("monorail_env:MonorailCurve-v1", **CURVE)
    preview = MonorailTrackPreviewEnv(route_preview_at="each_car", preview_distances_m=AHEAD_M, **CURVE)
    line = gym.make("monorail_env:MonorailLine-v1", route_preview_at="each_car", preview_distances_m=AHEAD_M)
    assert preview.observation_names == line.unwrapped.observation_names
    line.close()
    same = [preview.observation_names.index(name) for name in plain.unwrapped.observation_names]
    o1, _ = plain.reset(seed=11)
    o2, _ = preview.reset(seed=11)
    np.testing.assert_array_equal(o1, o2[same])
    rng = np.random.default_rng(0)
    a = preview.simulator.alignment
    n = len(preview.preview_distances_m)
    saw_curve = False
    for _ in range(250):
        action = rng.uniform(-1, 1, plain.action_space.shape).astype(np.float32)
        o1, r1, *_, i1 = plain.step(action)
        o2, r2, *_, i2 = preview.step(action)
        assert r1 == r2
        np.testing.assert_array_equal(i1["d2"], i2["d2"])
        np.testing.assert_array_equal(o1, o2[same])
        block = o2[preview.observation_structure["route_preview"]].reshape(4, 2 * n)
        for c in range(4):
            s = float(preview.simulator.car_position_m[c]) + preview.preview_distances_m
            np.testing.assert_allclose(block[c, :n], np.interp(s, a.s_m, a.curvature_1pm), atol=1e-12)
            np.testing.assert_allclose(block[c, n:], np.interp(s, a.s_m, a.roll_rad), atol=1e-12)
        saw_curve |= bool(np.abs(block[:, :n]).max() > 1e-3)
        speed = o2[preview.observation_structure["speed"]][0]
        assert speed == pytest.approx(float(preview.simulator.car_speed_mps.mean()), rel=1e-6)
    assert saw_curve  # the run reaches the transition into R100
    masses = o2[preview.observation_structure["car_mass"]]
    np.testing.assert_allclose(masses, [c.total_mass_kg / 1000 for c in preview.simulator.layout.cars], rtol=1e-6)
    copy = pickle.loads(pickle.dumps(preview))
    assert copy.observation_names == preview.observation_names and copy.route_preview_at == "each_car"
    plain.close()
    preview.close()
    copy.close()


def test_bad_preview_settings_are_refused_by_name():
    with pytest.raises(ValueError, match="route_preview_at = 'tail'"):
        MonorailTrackPreviewEnv(route_preview_at="tail")
    with pytest.raises(ValueError, match="preview_distances_m"):
        MonorailTrackPreviewEnv(preview_distances_m=[-5.0])
