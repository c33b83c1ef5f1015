"""A composite controller on development beams: each car's lateral dampers driven by the offset law
(``modal_skyhook@offset``), its vertical dampers by ``ppo:default`` (both command an offset on the
passive damper's force, so one env runs both), against passive, the law and the policy alone.

    python experiments/composite_dev.py --seed-base 4100000 --seeds 2 --out docs/control_operating_range/composite_dev

Why: over the operating range the law rides best laterally and the default PPO best vertically
(docs/control_operating_range.md); this measures whether the two halves combine before anything
is trained or shipped. The composite is the default's run folder with the per-car view's
``residual`` option (``law_dampers: lateral``, ``residual_dampers: vertical``, scale 1: the law
alone laterally, the policy's action alone vertically; ``agents/residual.LawResidual``), written to a
temporary folder and evaluated as any ``ppo:<folder>``. Development seeds only: nothing here is a
held-out result. Writes ``evaluation.csv`` and ``floors.md`` (``agents.floors``' rule), staged and
moved in whole.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from monorail_env.agents import evaluate
from monorail_env.agents.floors import EVALUATION_KEYS, evaluation_floors
from monorail_env.agents.train import policy_folder
from monorail_env.resume import staged_outputs

POLICY = "ppo:default"
LABEL = "composite: law lateral, ppo:default vertical"
#: The per-car view's residual option that makes the composite of the policy (see the module help).
COMPOSITE = {"law": "modal_skyhook", "residual_scale": 1.0, "law_dampers": "lateral", "residual_dampers": "vertical"}


def composite_folder(policy: str, where: Path) -> Path:
    """A copy of ``policy``'s run folder whose record puts the law on the lateral dampers."""
    source = policy_folder(*policy.split(":", 1))
    folder = where / "composite"
    shutil.copytree(source, folder)
    record = json.loads((folder / "env_kwargs.json").read_text())
    record["per_car"] = {**(record.get("per_car") or {}), "residual": COMPOSITE}
    (folder / "env_kwargs.json").write_text(json.dumps(record, indent=2))
    return folder


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed-base", type=int, default=4_100_000)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    seeds = [args.seed_base + k for k in range(args.seeds)]
    with tempfile.TemporaryDirectory() as tmp:
        composite = f"ppo:{composite_folder(POLICY, Path(tmp))}"
        df, _ = evaluate.evaluate(["passive", "modal_skyhook@offset", POLICY, composite],
                                  evaluate.operating_range_grid(), seeds, None, args.workers)
    df["controller"] = df["controller"].replace(composite, LABEL)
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
