"""``monorail evaluate --controllers passive,skyhook,ppo:<run folder>``: controllers against passive.

Every controller runs the same held-out irregularity seeds on every scenario of the grid (speed,
ISO 8608 class, load case, train or single car). Writes ``evaluation.csv`` (one row per controller,
scenario, seed and car), ``evaluation.md`` (mean ± std over seeds per controller and car, with the
change against passive), ``sperling_vs_speed.png`` and ``psd_passive_vs_active.png`` (with matplotlib, the
``plot`` extra).

Controllers: ``passive`` (the hydraulic dampers), ``mr_off`` (MR dampers at zero current), any law
of ``monorail_env.agents.laws.LAWS`` (classical, from the vehicle's own sensors; add ``@true`` for
the simulator's exact velocities, an upper bound), ``lqr_oracle`` (the full-state clipped-optimal
LQR of ``agents/oracle.py``: the simulator's exact state, so an upper reference, not deployable;
straight tracks), ``ppo:<folder>`` / ``sac:<folder>`` (a run
folder written by ``monorail train``; evaluated on the scenarios whose train length matches).

Interrupted (Ctrl-C, a kill, a crash), the same command resumes: every finished episode is kept in
``DIR/.evaluate_cache`` (``monorail_env.resume``) until the outputs are written whole.
"""

from __future__ import annotations

import argparse
import itertools
import multiprocessing as mp
import os
import re
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..envs.settings import without_passive_twin
from ..resume import JobCache
from . import laws

#: Held-out evaluation seeds start here (training uses seeds below EVAL_SEED_OFFSET of train.py).
EVAL_SEED_BASE = 2_000_000
HEADLINE = ("sperling_vertical", "sperling_lateral", "iso2631_vertical_rms_mps2", "iso2631_lateral_rms_mps2",
            "d2_max", "mean_damper_power_W")


@dataclass(frozen=True)
class Scenario:
    env_id: str
    speed_kmh: float
    track_class: str
    load_case: str


def full_grid() -> list[Scenario]:
    return [Scenario(e, v, c, load) for e, v, c, load in itertools.product(
        ("MonorailTrain-v0", "MonorailSingleCar-v0"), (20.0, 50.0, 80.0), ("A", "B", "C"), ("AW0", "AW3"))]


def quick_grid() -> list[Scenario]:
    return [Scenario("MonorailTrain-v0", 80.0, "B", "AW0")]


def _env_for(controller: str, scenario: Scenario, duration_s: float):
    import gymnasium as gym

    import monorail_env  # noqa: F401

    from . import fixed

    kwargs: dict[str, Any] = {"speed_kmh": scenario.speed_kmh, "track_class": scenario.track_class,
                              "load_case": scenario.load_case, "episode_duration": duration_s}
    policy_record = None
    env_id = scenario.env_id
    if fixed.is_fixed(controller):
        kwargs.update(fixed.env_kwargs_for(controller))
    elif controller.split(":", 1)[0] in ("ppo", "sac"):
        from .train import SB3Policy

        policy_record = SB3Policy(controller.split(":", 1)[1])
        kwargs = {**policy_record.env_kwargs, **kwargs}
        # the scenario's train or single car, in the env version the policy was trained on
        env_id = re.sub(r"-v\d+$", _env_version(policy_record.env_id), env_id)
        if env_id.endswith("-v1"):
            kwargs = without_passive_twin(kwargs)  # the reward is not used here: no twin to step
    else:
        raise ValueError(f"controller {controller!r}: use passive, mr_off, {fixed.ORACLE}, one of {list(laws.LAWS)} "
                         "(optionally with @true), ppo:<folder> or sac:<folder>")
    # the full info whatever the policy trained with: the evaluation reads the dampers' power
    env = gym.make(f"monorail_env:{env_id}", max_episode_steps=-1, **{**kwargs, "info_level": "full"})
    return env, policy_record


def _env_version(env_id: str) -> str:
    """The ``-vN`` suffix of a registered id."""
    m = re.search(r"-v\d+$", env_id)
    if m is None:
        raise ValueError(f"env id {env_id!r}: no -vN version suffix")
    return m.group(0)


def run_episode(controller: str, scenario: Scenario, seed: int, duration_s: float,
                record_psd: bool = False, gains: dict[str, dict[str, float]] | None = None) -> dict[str, Any]:
    """One episode; per-car rows plus, optionally, the floor-centre accelerations for PSDs.
    ``gains`` overrides a classical law's gains file (the tuner's candidates)."""
    from . import fixed

    env, policy = _env_for(controller, scenario, duration_s)
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    if policy is None:
        policy = fixed.make_policy(controller, env, gains=gains)
    elif hasattr(policy, "bind"):
        policy.bind(env)
    n_cars = u.simulator.scenario.n_cars
    if policy is not None and env.action_space.shape[0] != len(u.action_names):
        raise ValueError(f"controller {controller!r} does not fit {scenario.env_id}")
    power, trace = [], []
    zero = np.zeros(env.action_space.shape, np.float32)
    terminated = False
    while True:
        action = zero if policy is None else policy.predict(obs)[0]
        obs, _, terminated, truncated, info = env.step(action)
        power.append(info["damper_power"])
        if record_psd:
            s = u.observation_structure["floor_acceleration"]
            trace.append(obs[s].reshape(n_cars, 3, 2)[:, 1, :].copy())  # centre point, vertical/lateral
        if terminated or truncated:
            break
    summary = info["episode_summary"]
    iso = u.simulator.take_iso2631_ms()  # since the settle: the whole episode
    names = u.action_names
    power = np.mean(power, axis=0)
    rows = []
    for c in range(n_cars):
        mine = [i for i, n in enumerate(names) if n.startswith(f"car{c}_")]
        rows.append({
            "controller": controller, **asdict(scenario), "seed": seed, "car": c, "n_cars": n_cars,
            "sperling_vertical": summary["sperling_vertical"][c], "sperling_lateral": summary["sperling_lateral"][c],
            "d1_max": summary["d1_max"][c], "d2_max": summary["d2_max"][c],
            "iso2631_vertical_rms_mps2": float(np.sqrt(iso[c, 1, 0])),
            "iso2631_lateral_rms_mps2": float(np.sqrt(iso[c, 1, 1])),
            "mean_damper_power_W": float(power[mine].mean()) if mine else 0.0,
            "terminated": bool(terminated), "termination_reason": info.get("termination_reason", ""),
        })
    env.close()
    out: dict[str, Any] = {"rows": rows}
    if record_psd:
        out["trace"] = np.array(trace)
        out["dt"] = u.dt
    return out


def _job(args: tuple[str, Scenario, int, float, bool]) -> dict[str, Any]:
    return run_episode(*args)


def _inputs_digest(controller: str) -> str:
    """What a controller's episodes depend on besides the job: a policy folder's or the gains' bytes."""
    from ..resume import file_digest
    from .classical import gains_file

    kind, _, rest = controller.partition(":")
    if kind in ("ppo", "sac"):
        return file_digest(Path(rest)) if Path(rest).is_dir() else file_digest(Path(rest).parent)
    if controller.split("@")[0] in laws.LAWS:
        return file_digest(gains_file())
    return ""


def evaluate(controllers: list[str], scenarios: list[Scenario], seeds: list[int], duration_s: float,
             workers: int, progress: bool = True, cache: Any = None) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Every (controller, scenario, seed) episode; with a ``resume.JobCache``, finished episodes are
    taken from it and new ones stored in it as they finish, so an interrupted run can resume."""
    from tqdm.auto import tqdm

    fits = {}
    for ctrl in controllers:  # RL policies only run where their train length matches
        n = None
        if ctrl.split(":", 1)[0] in ("ppo", "sac"):
            from .train import load_policy

            rec = load_policy(ctrl.split(":", 1)[1])[2]
            n = 1 if rec["env_id"].startswith("MonorailSingleCar-") else rec["env_kwargs"].get("n_cars", 4)
        fits[ctrl] = n
    jobs = []
    for ctrl, sc, seed in itertools.product(controllers, scenarios, seeds):
        n_sc = 1 if sc.env_id == "MonorailSingleCar-v0" else 4
        if fits[ctrl] is not None and fits[ctrl] != n_sc:
            continue
        jobs.append((ctrl, sc, seed, duration_s, False))
    psd_sc = scenarios[0]
    psd_jobs = [(ctrl, psd_sc, seeds[0], duration_s, True) for ctrl in controllers
                if fits[ctrl] in (None, 1 if psd_sc.env_id == "MonorailSingleCar-v0" else 4)]
    results, traces = [], {}
    bar = tqdm(total=len(jobs) + len(psd_jobs), desc="evaluate: episodes", unit="ep", disable=not progress)
    everything = jobs + psd_jobs
    digests = {c: _inputs_digest(c) for c in controllers}
    outs, todo = [], []
    for j in everything:
        done = cache.get((j, digests[j[0]])) if cache is not None else None
        if done is not None:
            outs.append((j, done))
            bar.update(1)
        else:
            todo.append(j)

    def finished(j, out):
        if cache is not None:
            cache.put((j, digests[j[0]]), out)
        outs.append((j, out))
        bar.update(1)

    if workers <= 1:
        for j in todo:
            finished(j, _job(j))
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futs = {pool.submit(_job, j): j for j in todo}
            for f in as_completed(futs):
                finished(futs[f], f.result())
    bar.close()
    order = {j: i for i, j in enumerate(everything)}
    outs.sort(key=lambda jo: order[jo[0]])  # the same table whatever order the episodes finished in
    for job, out in outs:
        if job[4]:
            traces[job[0]] = (out["trace"], out["dt"])
        else:
            results += out["rows"]
    return pd.DataFrame(results), traces


#: Two-sided 95 % normal quantile: the half-width of the paired D2 difference's interval.
Z_95 = 1.959964


def _paired_d2(per_seed: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Per scenario and controller: the mean over seeds of (its episode D2 maximum minus passive's
    on the same seed) and the 95 % half-width of that mean (normal approximation; NaN for 1 seed)."""
    base = per_seed[per_seed["controller"] == "passive"][[*keys, "seed", "d2"]].rename(columns={"d2": "d2_passive"})
    paired = per_seed.merge(base, on=[*keys, "seed"])
    paired["diff"] = paired["d2"] - paired["d2_passive"]
    out = paired.groupby([*keys, "controller"])["diff"].agg(["mean", "std", "count"]).reset_index()
    out["half"] = Z_95 * out["std"] / np.sqrt(out["count"])
    return out[[*keys, "controller", "mean", "half"]].rename(columns={"mean": "d2_diff", "half": "d2_diff_half"})


def overview_markdown(df: pd.DataFrame) -> str:
    """One row per scenario and controller: Sperling indices averaged over cars and seeds with the
    change against passive, the seeds' spread of the car-mean lateral index, the worst D2 over every
    car and seed, and, as a statistic less at the mercy of one extreme event, the mean over seeds of
    each episode's D2 maximum and its paired difference to passive's with a 95 % interval."""
    keys = ["env_id", "speed_kmh", "track_class", "load_case"]
    per_seed = df.groupby([*keys, "controller", "seed"]).agg(
        lat=("sperling_lateral", "mean"), vert=("sperling_vertical", "mean"), d2=("d2_max", "max")).reset_index()
    agg = per_seed.groupby([*keys, "controller"]).agg(
        lat=("lat", "mean"), lat_std=("lat", "std"), vert=("vert", "mean"), d2=("d2", "max"),
        d2_mean=("d2", "mean"), seeds=("seed", "nunique")).reset_index()
    agg = agg.merge(_paired_d2(per_seed, keys), on=[*keys, "controller"], how="left")
    lines = ["| env | km/h | class | load | controller | seeds | W lateral | ΔW_lat | W vertical | ΔW_vert | D2 max "
             "| D2 episode max, mean | ΔD2 episode max (95 %) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for sc_key, g in agg.groupby(keys):
        base = g[g["controller"] == "passive"]
        for _, r in g.iterrows():
            d_lat = d_vert = d_d2 = ""
            if not base.empty:
                d_lat = f"{100 * (r['lat'] / base['lat'].iloc[0] - 1):+.1f} %"
                d_vert = f"{100 * (r['vert'] / base['vert'].iloc[0] - 1):+.1f} %"
            if r["controller"] != "passive" and pd.notna(r["d2_diff"]):
                d_d2 = f"{r['d2_diff']:+.3f}" + (f" ± {r['d2_diff_half']:.3f}" if pd.notna(r["d2_diff_half"]) else "")
            spread = 0.0 if pd.isna(r["lat_std"]) else r["lat_std"]
            lines.append(f"| {sc_key[0]} | {sc_key[1]:g} | {sc_key[2]} | {sc_key[3]} | {r['controller']} | "
                         f"{r['seeds']} | {r['lat']:.3f} ± {spread:.3f} | {d_lat} | {r['vert']:.3f} | {d_vert} | "
                         f"{r['d2']:.3f} | {r['d2_mean']:.3f} | {d_d2} |")
    return "\n".join(lines) + "\n"


def summary_markdown(df: pd.DataFrame) -> str:
    """Mean ± std over seeds per scenario, controller and car, with the change against passive."""
    keys = ["env_id", "speed_kmh", "track_class", "load_case", "car"]
    agg = df.groupby([*keys, "controller"])[list(HEADLINE)].agg(["mean", "std"]).reset_index()
    lines = []
    for sc_key, g in agg.groupby(keys[:-1]):
        lines += [f"### {sc_key[0]}, {sc_key[1]:g} km/h, class {sc_key[2]}, {sc_key[3]}", ""]
        for car, gc in g.groupby("car"):
            base = gc[gc[("controller", "")] == "passive"]
            lines += [f"Car {car}:", "", "| controller | " + " | ".join(HEADLINE) + " | ΔW_lat vs passive |",
                      "|---" * (len(HEADLINE) + 2) + "|"]
            for _, row in gc.iterrows():
                cells = [f"{row[(h, 'mean')]:.3f} ± {0.0 if pd.isna(row[(h, 'std')]) else row[(h, 'std')]:.3f}"
                         for h in HEADLINE]
                delta = ""
                if not base.empty:
                    ref = float(base[("sperling_lateral", "mean")].iloc[0])
                    delta = f"{100 * (row[('sperling_lateral', 'mean')] / ref - 1):+.1f} %"
                lines.append(f"| {row[('controller', '')]} | " + " | ".join(cells) + f" | {delta} |")
            lines.append("")
    return "\n".join(lines) + "\n"


def plots(df: pd.DataFrame, traces: dict[str, Any], out: Path) -> list[Path]:
    """The figures written into ``out`` (none without matplotlib, the ``plot`` extra)."""
    from scipy.signal import welch

    from ..plotting import pyplot

    plt = pyplot()
    if plt is None:
        return []

    from ..reproduction.figures import save_figure

    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    base = df[(df["track_class"] == df["track_class"].iloc[0]) & (df["load_case"] == df["load_case"].iloc[0])
              & (df["env_id"] == df["env_id"].iloc[0])]
    for ax, direction in zip(axes, ("vertical", "lateral"), strict=True):
        for ctrl, g in base.groupby("controller"):
            m = g.groupby("speed_kmh")[f"sperling_{direction}"].agg(["mean", "std"]).reset_index()
            ax.errorbar(m["speed_kmh"], m["mean"], yerr=m["std"].fillna(0), marker="o", capsize=3, label=ctrl)
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel(f"{direction} Sperling index W [-] (mean of cars)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    paths.append(save_figure(fig, out / "sperling_vs_speed.png", dpi=110))
    if traces:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for ax, d, direction in zip(axes, (0, 1), ("vertical", "lateral"), strict=True):
            for ctrl, (trace, dt) in traces.items():
                f, pxx = welch(trace[:, 0, d], fs=1.0 / dt, nperseg=min(256, len(trace)))
                ax.semilogy(f[1:], pxx[1:], label=ctrl)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"head car floor-centre {direction} PSD [(m/s²)²/Hz]")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        paths.append(save_figure(fig, out / "psd_passive_vs_active.png", dpi=110))
    return paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="monorail evaluate", description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--controllers", default="passive,mr_off,skyhook,groundhook,hybrid,add,sh_add,modal_skyhook",
                        help="comma-separated controllers (see the module help)")
    parser.add_argument("--quick", action="store_true", help="only MonorailTrain-v0, 80 km/h, class B, AW0")
    parser.add_argument("--seeds", type=int, default=3, help="held-out irregularity seeds per scenario")
    parser.add_argument("--seed-base", type=int, default=EVAL_SEED_BASE,
                        help=f"first held-out seed (default {EVAL_SEED_BASE}; e.g. 3000000 for a second, confirming "
                             "set that no training, validation or evaluation used)")
    parser.add_argument("--speeds", default=None, help="only these grid speeds, e.g. 50,80 (km/h)")
    parser.add_argument("--envs", default=None, help="only these grid envs, e.g. MonorailTrain-v0")
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", default="runs/evaluate")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if "passive" not in controllers:
        controllers.insert(0, "passive")
    if args.seeds < 1:
        parser.error(f"--seeds = {args.seeds}: must be >= 1")
    if args.seed_base < 0:
        parser.error(f"--seed-base = {args.seed_base}: must be >= 0")
    scenarios = quick_grid() if args.quick else full_grid()
    if args.speeds:
        try:
            speeds = {float(v) for v in args.speeds.split(",")}
        except ValueError:
            parser.error(f"--speeds = {args.speeds!r}: expected numbers separated by commas")
        scenarios = [sc for sc in scenarios if sc.speed_kmh in speeds]
    if args.envs:
        scenarios = [sc for sc in scenarios if sc.env_id in set(args.envs.split(","))]
    if not scenarios:
        parser.error(f"no grid scenario has --speeds {args.speeds} and --envs {args.envs}")
    seeds = [args.seed_base + i for i in range(args.seeds)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = JobCache(out / ".evaluate_cache")
    if len(cache):
        print(f"resuming: {len(cache)} finished episodes in {cache.folder}")
    df, traces = evaluate(controllers, scenarios, seeds, args.duration_s, args.workers, not args.no_progress,
                          cache=cache)
    with tempfile.TemporaryDirectory(dir=out) as stage:
        st = Path(stage)
        df.to_csv(st / "evaluation.csv", index=False)
        (st / "evaluation.md").write_text(
            "# Controllers against passive\n\n## Overview: mean of the cars (± the spread over seeds)\n\n"
            + overview_markdown(df) + "\n## Per car (mean ± std over seeds)\n\n" + summary_markdown(df))
        figures = [p.name for p in plots(df, traces, st)]
        for name in figures:
            os.replace(st / name, out / name)
        os.replace(st / "evaluation.csv", out / "evaluation.csv")
        os.replace(st / "evaluation.md", out / "evaluation.md")
    cache.clear()  # the outputs are complete: a rerun starts afresh
    mean = df.groupby("controller")[["sperling_lateral", "sperling_vertical", "d2_max"]].mean()
    print(mean.to_string(float_format=lambda x: f"{x:.3f}"))
    print(f"wrote {out / 'evaluation.csv'}, {out / 'evaluation.md'}" + "".join(f", {f}" for f in figures))
    return 0
