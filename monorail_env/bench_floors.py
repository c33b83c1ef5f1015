"""``monorail bench-targets``: the throughput targets (issue 13's "floors") measured in one run, each against its bound.

It runs, one after the other in one process, what ``monorail bench``, ``monorail bench-env``
(with ``--vector``) and ``monorail bench-train`` run, and reports each figure beside its floor:

- the four-car step against the hinged formulation's (``tyre_spin="mujoco"``), and against the bare
  ``mj_step`` of the 16-body skeleton;
- MonorailTrain env steps/s against HalfCheetah-v5's (one env, one process, the ids in turn);
- the threaded vector env, four trains on two threads, against one env, with the bare physics of
  the same trains on the same threads (no Python) in the same rounds: what the cores gave the
  physics alone then;
- SB3 PPO steps/s (4 envs) against HalfCheetah-v5's, with the faster of the threaded and the dummy
  vec env.

Each figure is a median of ratios taken within rounds that take turns, so a machine whose speed
drifts slows both sides alike (docs/scaling.md); ``--runs N`` measures everything N times in a
row, a column each, and counts in how many runs each floor was met (on the shared 2-vCPU VM the
figures moved by a quarter to a third between runs minutes apart). The table goes to the screen and, written whole, to
``floors.md`` and ``floors.json`` in ``--out``. ``--quick`` runs every stage at a small size (a
smoke run: its figures are noisy).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

#: The env id the floors are measured on (the id issue 13 measured); the vector env's trains (as
#: many as the PPO floor's envs: with one train per thread the trains' Python, which holds the GIL,
#: waits for the slowest physics and bounds the speedup at 2 / (1 + Python share) on any machine) and
#: its threads (the floor's two cores).
DEFAULT_ID, VECTOR_TRAINS, VECTOR_THREADS = "MonorailTrain-v0", 4, 2


@dataclasses.dataclass(frozen=True)
class Floor:
    """One floor: a figure (a ratio measured in one run), the side it must be on, and the bound."""

    key: str
    figure: str
    sense: str  # "<=" or ">="
    bound: float

    def met(self, value: float) -> bool:
        return value <= self.bound if self.sense == "<=" else value >= self.bound


#: Issue 13's floors (its section 3), in its order.
FLOORS = (
    Floor("step_vs_hinged", "four-car physics step / the hinged formulation's step", "<=", 0.5),
    Floor("step_vs_skeleton", "four-car physics step / the 16-body skeleton's bare mj_step", "<=", 3.0),
    Floor("env_vs_reference", "env steps/s / HalfCheetah-v5's (one env, one process)", ">=", 0.25),
    Floor("vector_speedup", f"threaded vector env, {VECTOR_TRAINS} trains on {VECTOR_THREADS} threads / one env",
          ">=", 1.7),
    Floor("ppo_vs_reference", "SB3 PPO steps/s (4 envs) / on HalfCheetah-v5", ">=", 0.5),
)

@dataclasses.dataclass(frozen=True)
class StageSizes:
    """How much each stage runs: physics steps per repeat and repeats (``bench``), env steps per id
    (``bench-env``), steps per train (the vector env), PPO env steps (``bench-train``)."""

    bench_steps: int
    bench_repeats: int
    env_steps: int
    vector_steps: int
    ppo_steps: int


#: The full run's sizes, and ``--quick``'s.
SIZES = {"full": StageSizes(4000, 7, 5000, 3000, 16384), "quick": StageSizes(200, 2, 200, 100, 2048)}


def measure(env_id: str = DEFAULT_ID, quick: bool = False,
            progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Every floor's figure and what it came from (the stages' own results), on this machine now."""
    from .agents.bench_train import bench_train
    from .bench import bench_models, hardware, kernel_vs_hinged
    from .envs.bench import REFERENCE_ID, bench_envs, bench_vector

    size = SIZES["quick" if quick else "full"]
    say = progress or (lambda _text: None)
    t0 = time.perf_counter()
    say("the four-car physics step, both tyre-spin formulations (monorail bench)")
    models = bench_models([(4, "mujoco"), (4, "kernel")], size.bench_steps, size.bench_repeats)
    step = kernel_vs_hinged(models, 4)
    say(f"{env_id} and {REFERENCE_ID}, env steps in turn (monorail bench-env)")
    envs = bench_envs([env_id, REFERENCE_ID], size.env_steps, rounds=5)
    mine, ref = envs
    say(f"{env_id}, {VECTOR_TRAINS} trains on {VECTOR_THREADS} threads against one (monorail bench-env --vector)")
    vector = bench_vector(env_id, VECTOR_TRAINS, size.vector_steps, rounds=5, num_threads=VECTOR_THREADS)
    say(f"SB3 PPO on {env_id} and {REFERENCE_ID} (monorail bench-train)")
    ppo = bench_train(env_id, n_envs=4, timesteps=size.ppo_steps)
    values = {
        "step_vs_hinged": step["step_ratio"],
        "step_vs_skeleton": step["kernel_step_over_skeleton_bare_step"],
        "env_vs_reference": mine["env_steps_per_s"] / ref["env_steps_per_s"],
        "vector_speedup": vector["speedup"],
        "ppo_vs_reference": ppo["ratio_to_reference"],
    }
    return {"env_id": env_id, "quick": quick, "hardware": hardware(), "wall_s": time.perf_counter() - t0,
            "floors": [{**dataclasses.asdict(f), "value": values[f.key], "met": f.met(values[f.key])}
                       for f in FLOORS],
            "vector_physics_ceiling": vector["physics_ceiling"],
            "stages": {"bench": models, "bench_env": envs, "bench_vector": vector, "bench_train": ppo}}


def summary(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per floor, over ``measure``'s runs: each run's figure, their median, and in how many it was met
    (each run's figure is a ratio taken within that run; the runs are not pooled)."""
    out = []
    for i, floor in enumerate(FLOORS):
        values = [run["floors"][i]["value"] for run in runs]
        out.append({**dataclasses.asdict(floor), "values": values, "median": statistics.median(values),
                    "met_runs": sum(floor.met(v) for v in values), "runs": len(values)})
    return out


def markdown(runs: Sequence[dict[str, Any]]) -> str:
    """The floors as a Markdown report: a column per run, the floor, in how many runs it was met,
    the machine, and the vector env's bare-physics speedup in each run."""
    first = runs[0]
    hw = first["hardware"]
    heads = [f"run {k + 1}" for k in range(len(runs))]
    walls = ", ".join(f"{r['wall_s']:.0f}" for r in runs)
    lines = [f"# Throughput floors on {first['env_id']}", "",
             f"{hw['cpu']}, {hw['logical_cores']} logical cores, python {hw['python']}, mujoco {hw['mujoco']}; "
             f"{len(runs)} run(s) of {walls} s"
             f"{' (--quick: smoke runs, noisy)' if first['quick'] else ''}.", "",
             "| figure | " + " | ".join(heads) + " | floor | met in |",
             "|---|" + "---|" * len(runs) + "---|---|"]
    for f in summary(runs):
        cells = " | ".join(f"{v:.3f}" for v in f["values"])
        lines.append(f"| {f['figure']} | {cells} | {f['sense']} {f['bound']:g} | {f['met_runs']} of {f['runs']} |")
    ceilings = " / ".join(f"{r['vector_physics_ceiling']:.2f}" for r in runs)
    lines += ["", f"The bare physics of the vector env's trains on the same threads ran at {ceilings} x one train "
              "alone in the same rounds (run by run): what the cores gave the physics then. The env can pass it: "
              "one env runs its Python after its physics, four overlap it with the other thread's physics.", ""]
    return "\n".join(lines)


class _StageBar:
    """``measure``'s progress: a stage names itself as it starts; the one before it is then done."""

    def __init__(self, bar: Any) -> None:
        self.bar, self.started = bar, False

    def __call__(self, text: str) -> None:
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_postfix_str(text[:60])


def _write_whole(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder: whole or not at all
    (opened with ``open``, so the file gets the user's umask, as any other output)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="monorail bench-targets",
                                     description=__doc__.split("\n\n")[0].replace("``", ""))
    parser.add_argument("--id", default=DEFAULT_ID, help=f"the monorail id (default {DEFAULT_ID}, issue 13's)")
    parser.add_argument("--quick", action="store_true", help="every stage at a small size (a smoke run)")
    parser.add_argument("--runs", type=int, default=1,
                        help="measure everything this many times in a row (a column each; a drifting machine)")
    parser.add_argument("--out", type=Path, default=Path("runs/bench_floors"),
                        help="folder for floors.md and floors.json (created)")
    parser.add_argument("--json", action="store_true", help="print the JSON instead of the table")
    args = parser.parse_args(argv)
    import monorail_env  # noqa: F401 - registers the ids

    from .envs import ENV_IDS

    if args.id not in ENV_IDS:
        parser.error(f"--id {args.id!r}: allowed values are {list(ENV_IDS)}")
    if args.runs < 1:
        parser.error(f"--runs {args.runs}: must be >= 1")
    args.out.mkdir(parents=True, exist_ok=True)
    from tqdm.auto import tqdm

    runs = []
    with tqdm(total=4 * args.runs, desc="bench-targets", unit="stage") as bar:
        for _ in range(args.runs):
            runs.append(measure(args.id, args.quick, _StageBar(bar)))
            bar.update(1)
    result = {"runs": runs, "summary": summary(runs)}
    report = markdown(runs)
    _write_whole(args.out / "floors.json", json.dumps(result, indent=2))
    _write_whole(args.out / "floors.md", report)
    print(json.dumps(result, indent=2) if args.json else report)
    print(f"written: {args.out / 'floors.md'}, {args.out / 'floors.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
