"""The shipped policies of agents/pretrained: each folder loads, `defaults.yaml` names folders that
exist, and the active-mode PPO rides better than passive laterally on its own id (a short episode
on a beam no study used), so a broken or mis-copied model fails here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from monorail_env.agents.evaluate import Scenario, run_episode
from monorail_env.agents.train import PRETRAINED_DIR, load_policy

FOLDERS = sorted(p for p in Path(PRETRAINED_DIR).iterdir() if (p / "model.zip").is_file())


def test_defaults_name_shipped_folders():
    defaults = yaml.safe_load((Path(PRETRAINED_DIR) / "defaults.yaml").read_text())
    assert set(defaults) == {"ppo", "sac"}
    for algo, folder in defaults.items():
        assert (Path(PRETRAINED_DIR) / folder / "model.zip").is_file(), (algo, folder)
        assert folder.startswith(algo + "_")


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_every_shipped_policy_loads_with_its_env_record(folder):
    model, norm, record = load_policy(folder)
    assert record["env_id"].startswith("Monorail")
    n_obs = model.observation_space.shape[0]
    if norm is not None:
        assert norm.obs_rms.mean.shape == (n_obs,)
        assert np.all(np.isfinite(norm.obs_rms.mean)) and np.all(norm.obs_rms.var > 0)


def test_the_active_ppo_rides_better_than_passive_on_its_own_id():
    scenario = Scenario("MonorailTrainActive-v1", 80.0, "B", "AW0")
    seed, duration_s = 6_390_000, 4.0
    passive = run_episode("passive", scenario, seed, duration_s)["rows"]
    ppo = run_episode("ppo:agents/pretrained/ppo_per_car_MonorailTrainActive-v1", scenario, seed, duration_s)["rows"]
    lateral = [np.mean([r["sperling_lateral"] for r in rows]) for rows in (passive, ppo)]
    assert np.isfinite(lateral).all()
    assert lateral[1] < 0.9 * lateral[0]  # held-out: -31 % over 20 s; 10 % here leaves room for a short beam


#: Folders made from another by pinning law or gate settings after training: (folder, source, the
#: mapping under ``per_car.residual`` of ``env_kwargs.json`` that gained keys, the keys and values
#: added). Nothing else may differ.
DERIVED = [
    ("ppo_per_car_composite_roll_MonorailLine-v1", "ppo_per_car_composite_MonorailLine-v1",
     ("gains", "vertical"), {"curve_relative_roll_Nspm": 36000.0}),
    ("sac_per_car_composite_clone_bc_roll_MonorailLine-v1", "sac_per_car_composite_clone_bc_MonorailLine-v1",
     ("gains", "vertical"), {"curve_relative_roll_Nspm": 36000.0}),
    ("ppo_per_car_composite_roll_crush_MonorailLine-v1", "ppo_per_car_composite_roll_MonorailLine-v1",
     ("gate",), {"load_weight": [1.0, 0.5], "load_speed_kmh": [65.0, 75.0]}),
    ("sac_per_car_composite_clone_bc_roll_crush_MonorailLine-v1", "sac_per_car_composite_clone_bc_roll_MonorailLine-v1",
     ("gate",), {"load_weight": [1.0, 0.5], "load_speed_kmh": [65.0, 75.0]}),
]


@pytest.mark.parametrize(("folder", "source", "where", "added"), DERIVED, ids=lambda x: str(x)[:24])
def test_a_derived_folder_is_its_source_with_settings_pinned(folder, source, where, added):
    """The same network, observation statistics and records; the env record differs by the keys added
    to the residual option (docs/control_operating_range.md: "Relative roll damping on curves", "The
    learned half's weight at crush load"): a mis-copied or retrained file fails here."""
    import json

    new, old = Path(PRETRAINED_DIR) / folder, Path(PRETRAINED_DIR) / source
    assert sorted(p.name for p in new.iterdir()) == sorted(p.name for p in old.iterdir())
    for path in old.iterdir():
        if path.name != "env_kwargs.json":
            assert (new / path.name).read_bytes() == path.read_bytes(), path.name
    record_new, record_old = (json.loads((f / "env_kwargs.json").read_text()) for f in (new, old))
    mapping_new, mapping_old = record_new["per_car"]["residual"], record_old["per_car"]["residual"]
    for part in where:
        mapping_new, mapping_old = mapping_new[part], mapping_old[part]
    for key, value in added.items():
        assert mapping_new.pop(key) == value
        assert key not in mapping_old
    assert record_new == record_old


@pytest.mark.parametrize("algo", ["ppo", "sac"])
@pytest.mark.parametrize(("speed_kmh", "load_case"), [(80.0, "AW0"), (50.0, "AW3")])
def test_the_default_policies_ride_better_than_passive_on_an_unseen_beam(algo, speed_kmh, load_case):
    """``ppo:default`` and ``sac:default`` against passive on the same short beam (a seed no study used),
    empty at line speed and at crush load at 50 km/h (where the gate's load term blends in the law):
    both Sperling indices below passive's (on the held-out grids' 20 s episodes about −11 / −7 % and
    −9 / −7 %; here 5 s, −5 … −10 %), so a
    mis-copied model, a broken gate or a wrong default fails here."""
    scenario = Scenario("MonorailTrain-v1", speed_kmh, "B", load_case)
    seed, duration_s = 6_390_001, 5.0
    passive = run_episode("passive", scenario, seed, duration_s)["rows"]
    policy = run_episode(f"{algo}:default", scenario, seed, duration_s)["rows"]
    for axis in ("sperling_lateral", "sperling_vertical"):
        ride = [np.mean([r[axis] for r in rows]) for rows in (passive, policy)]
        assert np.isfinite(ride).all()
        assert ride[1] < ride[0], (axis, ride)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_defaults_gate_gives_each_car_its_load_weight(algo):
    """The shipped defaults bound as ``monorail evaluate`` binds them: after one step at 50 km/h (below
    the load term's 65 km/h) the gate's per-car weight is 0.5 at crush load and 1 empty (the speed term
    is 1 above 40 km/h, a straight has no curve term), so a folder whose gate lost its load term fails."""
    from monorail_env.agents import evaluate as ev

    for load_case, weight in (("AW3", 0.5), ("AW0", 1.0)):
        scenario = Scenario("MonorailTrain-v1", 50.0, "B", load_case)
        controller = f"{algo}:default"
        env = ev.episode_env(controller, *ev._env_kwargs(controller, scenario, 0.2))
        try:
            obs, _ = env.reset(seed=6_390_002)
            policy = ev._load_policy(controller)
            policy.bind(env)
            policy.predict(obs)
            np.testing.assert_array_equal(policy._base.gate_weight, np.full(4, weight))
        finally:
            env.close()
