"""experiments/composite_dev.py: its gate parsing, the composite folders it writes, and the part of the
grid ``--envs`` / ``--loads`` keep (the episodes themselves are ``agents.evaluate``'s, tested there)."""

from __future__ import annotations

import json

import pytest
from experiment_script import load_script

from monorail_env.agents import evaluate
from monorail_env.agents.train import policy_folder


def test_a_gate_is_a_preset_or_json_and_a_bad_one_is_refused_by_name():
    m = load_script("composite_dev")
    assert m.parse_gate("speed") == {"speed_kmh": [25.0, 40.0]}
    assert m.parse_gate('{"load_weight": [1.0, 0.5]}') == {"load_weight": [1.0, 0.5]}
    with pytest.raises(ValueError, match="--gate 'fast': neither a preset"):
        m.parse_gate("fast")
    with pytest.raises(ValueError, match=r"gate.load_weight = \[2, 0\]"):
        m.parse_gate('{"load_weight": [2, 0]}')


def test_a_gated_composite_folder_replaces_only_the_gate(tmp_path):
    """The default's folder copied with ``gate`` in its residual option; every other record key kept."""
    m = load_script("composite_dev")
    source = policy_folder("ppo", "default")
    gate = {"speed_kmh": [25.0, 40.0], "load_weight": [1.0, 0.5]}
    folder = m.composite_folder(source, tmp_path, gate)
    new, old = (json.loads((f / "env_kwargs.json").read_text()) for f in (folder, source))
    assert new["per_car"]["residual"].pop("gate") == gate
    old["per_car"]["residual"].pop("gate")
    assert new == old
    assert (folder / "model.zip").read_bytes() == (source / "model.zip").read_bytes()
    assert m.composite_folder(source, tmp_path, gate) == folder  # the same gate: the same folder


def test_envs_and_loads_keep_that_part_of_the_grid(monkeypatch, tmp_path, capsys):
    """``--envs MonorailLine-v1 --loads AW3``: the one line scenario at crush load goes to the evaluation;
    an unknown load case stops with the parser's error naming it."""
    m = load_script("composite_dev")
    seen = {}

    class Stop(Exception):
        pass

    def fake_evaluate(controllers, scenarios, seeds, *args, **kwargs):
        seen.update(controllers=controllers, scenarios=scenarios, seeds=seeds)
        raise Stop

    monkeypatch.setattr(evaluate, "evaluate", fake_evaluate)
    with pytest.raises(Stop):
        m.main(["--envs", "MonorailLine-v1", "--loads", "AW3", "--seeds", "2", "--out", str(tmp_path / "o")])
    assert [(s.env_id, s.load_case) for s in seen["scenarios"]] == [("MonorailLine-v1", "AW3")]
    assert seen["seeds"] == [4_100_000, 4_100_001]
    with pytest.raises(Stop):
        m.main(["--loads", "AW3", "--out", str(tmp_path / "o")])
    assert {s.load_case for s in seen["scenarios"]} == {"AW3"} and len(seen["scenarios"]) == 11
    with pytest.raises(SystemExit):
        m.main(["--loads", "AW9", "--out", str(tmp_path / "o")])
    assert "'AW9'" in capsys.readouterr().err
    with pytest.raises(Stop):
        m.main(["--envs", " MonorailLine-v1, ", "--loads", "AW3 ,", "--out", str(tmp_path / "o")])
    assert [(s.env_id, s.load_case) for s in seen["scenarios"]] == [("MonorailLine-v1", "AW3")]
    gate = '{"load_weight": [1.0, 0.5]}'
    with pytest.raises(Stop):
        m.main(["--policy", "sac:default", "--envs", "MonorailLine-v1", "--gate", gate, "--out", str(tmp_path / "o")])
    sac = [c for c in seen["controllers"] if c.startswith("sac:")]
    # the composite and its gated copy, both SAC
    assert len(sac) == 2 and not any(c.startswith("ppo:") for c in seen["controllers"])


def test_a_checkpoint_policy_is_copied_into_a_run_folder_of_its_own(tmp_path):
    """``--policy ppo:<run>/checkpoints/<zip>``: the checkpoint, its statistics and the run's records in
    a run folder; a retrained checkpoint at the same path gets a new one (a kept cache never serves it)."""
    m = load_script("composite_dev")
    source = policy_folder("ppo", "default")
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    for record in ("env_kwargs.json", "train_info.json"):
        (run / record).write_bytes((source / record).read_bytes())
    ckpt = run / "checkpoints" / "ppo_MonorailLine-v1_400_steps.zip"
    ckpt.write_bytes(b"first")
    (run / "checkpoints" / "ppo_MonorailLine-v1_vecnormalize_400_steps.pkl").write_bytes(b"norm")
    folder, controller = m.policy_run_folder(f"ppo:{ckpt}", tmp_path / "where")
    assert controller == f"ppo:{folder}" and (folder / "model.zip").read_bytes() == b"first"
    assert (folder / "vecnormalize.pkl").read_bytes() == b"norm" and (folder / "env_kwargs.json").is_file()
    ckpt.write_bytes(b"retrained")
    again, _ = m.policy_run_folder(f"ppo:{ckpt}", tmp_path / "where")
    assert again != folder and (again / "model.zip").read_bytes() == b"retrained"
