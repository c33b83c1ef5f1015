"""The env's observation and action names are public API spelt by ``monorail_env.names``: a few of each
id's entries written out here by hand (not built by the module), their counts from the blocks the
class docstring lists, and every name read back by the parsers (its car, its damper's parts, its
floor channel's parts)."""

from __future__ import annotations

from env_helpers import make

from monorail_env import names as N


def _check_round_trip(u) -> None:
    """Each action name a bogie damper that parses back to itself; each floor channel likewise; every
    channel of a car carries that car (``names.car_of``), and the train's channels none."""
    for a in u.action_names:
        d = N.parse_damper_name(a)
        assert d is not None and N.damper_name(*d) == a
    n_cars = u.simulator.scenario.n_cars
    for o in u.observation_names:
        floor = N.parse_floor_acceleration_column(o)
        if floor is not None:
            assert N.floor_acceleration_column(*floor) == o
        car = N.car_of(o)
        assert car is None or 0 <= car < n_cars, o
    assert {N.car_of(o) for o in u.observation_names} - {None} == set(range(n_cars))


def test_monorail_train_v1_names():
    u = make("MonorailTrain-v1", episode_duration=0.05).unwrapped
    obs, act = u.observation_names, u.action_names
    # 24 floor accelerations, 12 angular, 24 damper velocities and strokes, 24 previous actions,
    # 24 floor-velocity estimates, 12 rate gyros (v1: every observe_* but speed and the imbalance)
    assert len(act) == 24 and len(obs) == 24 + 12 + 2 * 24 + 24 + 24 + 12
    assert act[:4] == ["car0_front_bogie_lateral_damper", "car0_front_bogie_vertical_damper_l",
                       "car0_front_bogie_vertical_damper_r", "car0_rear_bogie_lateral_damper"]
    assert act[-1] == "car3_rear_bogie_vertical_damper_r"
    assert obs[:3] == ["car0_front_acc_vertical_mps2", "car0_front_acc_lateral_mps2", "car0_centre_acc_vertical_mps2"]
    assert obs[24:27] == ["car0_angacc_roll_radps2", "car0_angacc_pitch_radps2", "car0_angacc_yaw_radps2"]
    assert obs[36] == "car0_front_bogie_lateral_damper_velocity_mps"
    assert obs[60] == "car0_front_bogie_lateral_damper_stroke_m"
    assert obs[84] == "car0_front_bogie_lateral_damper_previous_action"
    assert obs[108:110] == ["car0_front_vel_vertical_mps", "car0_front_vel_lateral_mps"]
    assert obs[-3:] == ["car3_angvel_roll_radps", "car3_angvel_pitch_radps", "car3_angvel_yaw_radps"]
    assert u._bogie_names[:3] == ["car0_front_bogie", "car0_rear_bogie", "car1_front_bogie"]
    _check_round_trip(u)


def test_monorail_line_v1_each_car_preview_names():
    u = make("MonorailLine-v1", episode_duration=0.05, route_preview_at="each_car").unwrapped
    obs = u.observation_names
    assert "speed_mps" in obs and N.car_of("speed_mps") is None
    mass = obs[u.observation_structure["car_mass"]]
    assert mass == ["car0_mass_t", "car1_mass_t", "car2_mass_t", "car3_mass_t"]
    preview = obs[u.observation_structure["route_preview"]]
    assert preview[:5] == ["car0_route_curvature_0m_1pm", "car0_route_curvature_10m_1pm",
                           "car0_route_curvature_20m_1pm", "car0_route_curvature_40m_1pm", "car0_route_cant_0m_rad"]
    assert len(preview) == 4 * 8 and preview[-1] == "car3_route_cant_40m_rad"
    _check_round_trip(u)


def test_single_car_names_with_every_block():
    u = make("MonorailSingleCar-v1", episode_duration=0.05, observe_speed=True,
             observe_stabilizing_imbalance=True).unwrapped
    obs, act = u.observation_names, u.action_names
    assert act == ["car0_front_bogie_lateral_damper", "car0_front_bogie_vertical_damper_l",
                   "car0_front_bogie_vertical_damper_r", "car0_rear_bogie_lateral_damper",
                   "car0_rear_bogie_vertical_damper_l", "car0_rear_bogie_vertical_damper_r"]
    assert obs[obs.index("speed_mps") + 1:obs.index("speed_mps") + 2] == ["car0_front_vel_vertical_mps"]
    assert obs[-2:] == ["car0_front_bogie_stabilizing_imbalance", "car0_rear_bogie_stabilizing_imbalance"]
    # 6 floor, 3 angular, 6 damper velocities, strokes and previous actions each, speed, 6 floor
    # velocities, 3 rate gyros, 2 bogie imbalances
    assert len(obs) == 6 + 3 + 3 * 6 + 1 + 6 + 3 + 2
    _check_round_trip(u)


def test_damper_groups_select_by_the_parsed_kind():
    lateral = make("MonorailTrain-v0", n_cars=2, episode_duration=0.05, controlled_dampers="lateral").unwrapped
    assert lateral.action_names == ["car0_front_bogie_lateral_damper", "car0_rear_bogie_lateral_damper",
                                    "car1_front_bogie_lateral_damper", "car1_rear_bogie_lateral_damper"]
    vertical = make("MonorailTrain-v0", n_cars=2, episode_duration=0.05, controlled_dampers="vertical").unwrapped
    assert len(vertical.action_names) == 8 and vertical.action_names[1] == "car0_front_bogie_vertical_damper_r"
    assert all(N.parse_damper_name(a).kind == "vertical" for a in vertical.action_names)
