"""A composite controller on development beams: each car's lateral dampers driven by the offset law
(``modal_skyhook@offset``), its vertical dampers by a per-car policy (default ``ppo:default``; both
command an offset on the passive damper's force, so one env runs both), against passive, the law
and the policy alone; with ``--gate``, also the composite whose gate hands the vertical dampers back
to the law at low speed and near curves (``agents/residual.GATE_KEYS``).

    python experiments/composite_dev.py --seed-base 4100000 --seeds 2 --out docs/control_operating_range/composite_dev
    python experiments/composite_dev.py --seed-base 4100000 --seeds 2 --out /tmp/gate_dev \\
        --policy ppo:runs/line/ppo_comp_s0/checkpoints/ppo_MonorailLine-v1_100000_steps.zip --gate speed_curves

Why: over the operating range the law rides best laterally and the default PPO best vertically
(docs/control_operating_range.md); this measures whether the two halves combine before anything
is trained or shipped. The composite is the policy's run folder with the per-car view's
``residual`` option (``law_dampers: lateral``, ``residual_dampers: vertical``, scale 1: the law
alone laterally, the policy's action alone vertically; ``agents/residual.LawResidual``), written to a
temporary folder and evaluated as any ``ppo:<folder>``. A policy trained as the composite (its
record has ``per_car.residual`` already) is its own composite: its residual option is kept, and it
has no "policy alone" row (its lateral outputs were never used in training). ``--policy`` may name
a checkpoint ``<run>/checkpoints/<prefix>_<steps>_steps.zip``: ``ppo:<folder>`` loads a folder's
``model.zip`` only, so the checkpoint (and its ``vecnormalize`` of the same steps) is copied into a run
folder with the run's records first. ``--gate`` (repeatable) is a JSON mapping or a name of
``GATE_PRESETS``; each gate adds one row set, labelled with its JSON. ``--cache DIR`` keeps finished
episodes (and the composite folders) in DIR, so a rerun with another gate runs only its own
episodes. Development seeds only: nothing here is a held-out result. Writes ``evaluation.csv`` and
``floors.md`` (``agents.floors``' rule), staged and moved in whole. ``--envs`` and ``--loads`` keep
part of the operating-range grid (``evaluate.build_grid``), e.g. the line at crush load.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

from monorail_env.agents import evaluate
from monorail_env.agents.floors import EVALUATION_KEYS, evaluation_floors
from monorail_env.agents.residual import Gate
from monorail_env.agents.train import checkpoint_run_folder, policy_folder
from monorail_env.resume import JobCache, staged_outputs

POLICY = "ppo:default"
LAW = "modal_skyhook@offset"
#: The per-car view's residual option that makes the composite of the policy (see the module help).
COMPOSITE = {"law": "modal_skyhook", "residual_scale": 1.0, "law_dampers": "lateral", "residual_dampers": "vertical"}
#: Named gates for ``--gate``: the speed term alone; with the curve term at the law's own lead and hold
#: (modal_skyhook in agents/controllers.yaml); with the curve term only while a car is on curvature or cant.
GATE_PRESETS: dict[str, dict[str, Any]] = {
    "speed": {"speed_kmh": [25.0, 40.0]},
    "speed_curves": {"speed_kmh": [25.0, 40.0], "curves": True, "curve_lead_m": 10.0, "curve_hold_s": 6.0},
    "speed_on_curves": {"speed_kmh": [25.0, 40.0], "curves": True, "curve_lead_m": 0.0, "curve_hold_s": 0.0},
    "speed_tight_curves_250": {"speed_kmh": [25.0, 40.0], "curves": True, "curve_radius_below_m": 250.0},
    "speed_tight_curves_400": {"speed_kmh": [25.0, 40.0], "curves": True, "curve_radius_below_m": 400.0},
}
CHECKPOINT = re.compile(r"(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip")


def parse_gate(text: str) -> dict[str, Any]:
    """A ``--gate`` value: a preset's name or a JSON mapping, checked as ``LawResidual`` will."""
    if text in GATE_PRESETS:
        gate = dict(GATE_PRESETS[text])
    else:
        try:
            gate = json.loads(text)
        except json.JSONDecodeError:
            raise ValueError(f"--gate {text!r}: neither a preset ({sorted(GATE_PRESETS)}) nor JSON") from None
    Gate.parse(gate)
    return gate


def policy_run_folder(policy: str, where: Path) -> tuple[Path, str]:
    """The run folder of ``policy`` (``ppo:<folder>``, ``ppo:default``, or ``ppo:`` a checkpoint zip in
    a run's ``checkpoints/``, which is copied into a run folder under ``where`` first; ``sac:`` alike)
    and the controller that evaluates it."""
    algo, name = policy.split(":", 1)
    path = Path(name)
    match = CHECKPOINT.fullmatch(path.name) if path.suffix == ".zip" else None
    if match is None or path.parent.name != "checkpoints":
        return policy_folder(algo, name), policy
    if not path.is_file():
        raise ValueError(f"--policy {policy!r}: no checkpoint {path}")
    norm = path.with_name(f"{match['prefix']}_vecnormalize_{match['steps']}_steps.pkl")
    # named by the run's path and the files' bytes: a kept --cache never serves another run's model
    folder = checkpoint_run_folder(path.parent.parent, f"checkpoint_{algo}_{match['steps']}", path, norm, where)
    return folder, f"{algo}:{folder}"


def _items(text: str | None) -> list[str] | None:
    """A comma-separated option's items, stripped, empty ones dropped (None: the option is absent)."""
    return None if text is None else [t.strip() for t in text.split(",") if t.strip()]


def composite_folder(source: Path, where: Path, gate: dict[str, Any] | None = None) -> Path:
    """A copy of the run folder ``source`` whose record puts the law on the lateral dampers (a record
    with a residual option already keeps it), with ``gate`` on the residual option if given: it
    replaces the folder's own gate whole (name every term the composite should keep)."""
    record = json.loads((source / "env_kwargs.json").read_text())
    per_car = dict(record.get("per_car") or {})
    residual = dict(per_car.get("residual") or COMPOSITE)
    if gate is not None:
        residual["gate"] = gate
    per_car["residual"] = residual
    record["per_car"] = per_car
    text = json.dumps(record, indent=2)
    folder = where / f"composite_{hashlib.sha256((str(source.resolve()) + text).encode()).hexdigest()[:12]}"
    if not folder.is_dir():
        shutil.copytree(source, folder)
        (folder / "env_kwargs.json").write_text(text)
    return folder


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed-base", type=int, default=4_100_000)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--policy", default=POLICY,
                        help="ppo:<folder>, ppo:default or ppo:<run>/checkpoints/<zip> (sac: likewise)")
    parser.add_argument("--gate", action="append", default=[],
                        help=f"a gate (JSON mapping or one of {sorted(GATE_PRESETS)}), replacing the policy's own "
                             "gate whole; repeatable")
    parser.add_argument("--envs", help="these grid ids only, e.g. MonorailLine-v1 (default: the whole grid)")
    parser.add_argument("--loads", help="these load cases only, e.g. AW3 (default: the grid's)")
    parser.add_argument("--cache", help="a folder keeping finished episodes between runs (default: none)")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    if not args.policy.startswith(("ppo:", "sac:")):
        parser.error(f"--policy {args.policy!r}: expected ppo:<folder>, ppo:default, a checkpoint zip, or the "
                     "same with sac:")
    try:
        gates = [parse_gate(text) for text in args.gate]
    except ValueError as exc:
        parser.error(str(exc))
    try:
        scenarios = evaluate.build_grid("operating-range", envs=_items(args.envs), loads=_items(args.loads))
    except ValueError as exc:
        parser.error(str(exc))
    seeds = [args.seed_base + k for k in range(args.seeds)]
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(args.cache) / "folders" if args.cache else Path(tmp)
        source, policy = policy_run_folder(args.policy, where)
        own_composite = "residual" in (json.loads((source / "env_kwargs.json").read_text()).get("per_car") or {})
        label = f"composite: law lateral, {args.policy} vertical"
        algo = args.policy.split(":", 1)[0]
        labels = {f"{algo}:{composite_folder(source, where)}": label}
        for gate in gates:
            labels[f"{algo}:{composite_folder(source, where, gate)}"] = (f"gated {label}, gate {json.dumps(gate)} "
                                                                         "(replacing its own)")
        alone = [] if own_composite else [policy]
        df, _ = evaluate.evaluate(["passive", LAW, *alone, *labels], scenarios, seeds, None,
                                  args.workers, cache=JobCache(Path(args.cache) / "episodes") if args.cache else None)
    df["controller"] = df["controller"].replace({**labels, **({alone[0]: args.policy} if alone else {})})
    table = evaluation_floors(df)
    summary = table.groupby("controller").agg(worse=("worse_than_passive", "sum"),
                                              mean_d_lateral_pct=("d_lateral_pct", "mean"),
                                              mean_d_vertical_pct=("d_vertical_pct", "mean"))
    md = (f"# A composite controller on development seeds {seeds}\n\n" + summary.round(3).to_markdown() + "\n\n"
          + table[[*EVALUATION_KEYS, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max", "worse_than_passive"]]
          .round(3).to_markdown(index=False) + "\n")
    with staged_outputs(Path(args.out)) as stage:
        df.to_csv(stage / "evaluation.csv", index=False)
        (stage / "floors.md").write_text(md)
    print(md.split("\n\n")[1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
