"""The ``monorail`` command: ``monorail <subcommand> [options]``.

Each subcommand's module is imported only when it runs, so ``monorail --help`` stays instant.
"""

from __future__ import annotations

import importlib
import os
import sys

#: name: (module with a ``main(argv) -> int``, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "reproduce": ("monorail_env.reproduction.cli",
                  "reproduce the paper's single-car versus train comparisons (report, figures)"),
    "demo": ("monorail_env.demo", "simulate the passive four-car train at 80 km/h and print a table per car"),
    "bench": ("monorail_env.bench", "time one physics step of the single car and the four-car train"),
    "bench-env": ("monorail_env.envs.bench", "env steps/s of every id beside Gymnasium's HalfCheetah-v5"),
    "bench-train": ("monorail_env.agents.bench_train", "SB3 PPO steps/s on a monorail id beside HalfCheetah-v5"),
    "bench-targets": ("monorail_env.bench_floors",
                      "the throughput targets (step, env, vector env, PPO) in one run, each against its bound"),
    "train": ("monorail_env.agents.train", "train PPO or SAC (SB3) on an env id with the zoo-format hyperparameters"),
    "evaluate": ("monorail_env.agents.evaluate", "controllers against passive on held-out seeds: CSV, Markdown, plots"),
    "tune": ("monorail_env.agents.tune", "grid-search a classical semi-active law's gains on one scenario"),
    "metrics": ("monorail_env.metrics.cli", "ride-comfort and safety summary of a recorded run (CSV/Parquet)"),
    "modes": ("monorail_env.analysis.modes_cli", "modes of the car or train about its running state"),
    "frf": ("monorail_env.analysis.frf_cli", "frequency response from the beam's profiles to the floor, per car"),
    "sensitivity": ("monorail_env.analysis.sensitivity_cli", "Morris screening of the estimated parameters (claims)"),
    "wind-curve": ("monorail_env.analysis.wind_curve_cli", "the gust at which D2 reaches 0.8 against train speed"),
    "fuzz": ("monorail_env.fuzz", "random ids, settings and actions: counts of steps, NaNs, exceptions, ends"),
    "video": ("monorail_env.video", "an MP4 of a scenario: the controlled train beside its passive twin"),
}
#: Former command names, still accepted (with a one-line notice on stderr): old name -> the command's name now.
#: Not listed by ``--help`` or in the docs. ``bench-floors``: "floor" read as the car's floor.
DEPRECATED_COMMANDS: dict[str, str] = {"bench-floors": "bench-targets"}


def _installed_version() -> str:
    """The installed distribution's version (what pip reports), not a copy kept in the source."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("monorail-env")
    except PackageNotFoundError:  # a source tree on sys.path without an install
        return "0+unknown"


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print("usage: monorail <command> [options]\n\ncommands:")
        width = max(map(len, COMMANDS)) + 2
        for name, (_, text) in COMMANDS.items():
            print(f"  {name:<{width}}{text}")
        print("\n'monorail <command> --help' shows a command's options; 'monorail --version' the version.")
        return 0 if args else 2
    if args[0] == "--version":
        print(f"monorail-env {_installed_version()}")
        return 0
    name, rest = args[0], args[1:]
    if name in DEPRECATED_COMMANDS:
        print(f"monorail: '{name}' is deprecated and will be removed; use 'monorail {DEPRECATED_COMMANDS[name]}'",
              file=sys.stderr)
        name = DEPRECATED_COMMANDS[name]
    if name not in COMMANDS:
        print(f"monorail: unknown command {name!r}; choose from {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    try:
        return importlib.import_module(COMMANDS[name][0]).main(rest)
    except ValueError as exc:  # bad settings: the message names them; a traceback would bury it
        if os.environ.get("MONORAIL_DEBUG"):
            raise
        print(f"monorail {name}: error: {exc}\n(MONORAIL_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
