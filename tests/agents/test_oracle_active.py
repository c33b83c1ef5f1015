"""The active LQR oracle (issue 29 §2): the clipped oracle's design on the force actuators, without the
dissipativity clip, rides at least as well as the clipped one on the same beam."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.agents import fixed, oracle

KW = {"comfort_baseline": "none", "track_class": "B", "episode_duration": 4.0}


def _ride(controller: str, seed: int) -> dict:
    env = gym.make("MonorailSingleCar-v1", **{**KW, **fixed.env_kwargs_for(controller)}).unwrapped
    info = fixed.ride_episode(env, fixed.make_policy(controller, env), seed)
    env.close()
    assert not info.get("termination_reason"), (controller, info.get("termination_reason"))
    return info["episode_summary"]


@pytest.mark.parametrize("seed", [5290100])
def test_the_active_oracle_rides_at_least_as_well_as_the_clipped_one_on_the_same_beam(seed):
    """Paired: one beam, both oracles, each with the shipped weights; the Sperling index is no worse
    in either direction and D2 stays well below its limit. (Measured on four cars, 80 km/h, class
    B: lateral -30 % against the clipped oracle's -10 %; docs/active.md.)"""
    clipped, active = _ride(fixed.ORACLE, seed), _ride(fixed.ACTIVE_ORACLE, seed)
    assert max(active["sperling_lateral"]) <= max(clipped["sperling_lateral"])
    assert max(active["sperling_vertical"]) <= max(clipped["sperling_vertical"])
    assert max(active["d2_max"]) < 0.8


def test_the_active_design_is_stabilising_and_refuses_a_mode_it_cannot_design_for():
    env = gym.make("MonorailSingleCar-v1", **{**KW, **fixed.env_kwargs_for(fixed.ACTIVE_ORACLE)})
    design = oracle.design_lqr(env)
    assert design.closed_loop_spectral_radius < 1.0 and np.all(np.isfinite(design.gain))
    env.close()
    env = gym.make("MonorailSingleCar-v1", **{**KW, "action_mode": "force"})
    with pytest.raises(ValueError, match="action_mode = 'force'"):
        oracle.design_lqr(env)
    env.close()


def test_the_controllers_name_their_action_modes():
    assert fixed.env_kwargs_for(fixed.ACTIVE_ORACLE)["action_mode"] == "active"
    assert fixed.env_kwargs_for("skyhook_active")["action_mode"] == "active"
    assert fixed.env_kwargs_for("skyhook")["action_mode"] == "force"
    assert fixed.env_kwargs_for(fixed.ORACLE)["action_mode"] == "passive_offset"
    assert fixed.is_fixed(fixed.ACTIVE_ORACLE) and fixed.is_fixed("skyhook_active@true")


def test_the_active_oracle_is_an_evaluation_row_on_straights_only():
    import math

    from monorail_env.agents.evaluate import Scenario, run_env_id, run_episode

    row = run_episode(fixed.ACTIVE_ORACLE, Scenario("MonorailSingleCar-v1", 80.0, "B", "AW0"), 11, 1.0)["rows"][0]
    assert not row["terminated"] and math.isfinite(row["sperling_lateral"])
    env_id, why = run_env_id(fixed.ACTIVE_ORACLE, Scenario("MonorailCurve-v1", 36.0, "A", "AW0"))
    assert env_id is None and "straight" in why
