"""``monorail metrics RUN.csv|RUN.parquet --out DIR``: summarise a recorded run.

Writes DIR/summary.csv and DIR/summary.md whole or not at all (each is written to a temporary
file in DIR and moved into place with ``os.replace`` only after both are complete), then prints
the Markdown. Exit status: 0 on success, 1 for unreadable or invalid run data, 2 for bad
command-line usage (argparse).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import pandas as pd

from monorail_env.metrics.en12299 import EN12299_BLOCK_S
from monorail_env.metrics.iso2631 import MTVV_INTEGRATION_TIME_S
from monorail_env.metrics.sperling import (
    SPERLING_F_MAX_DEFAULT_HZ,
    SPERLING_OVERLAP_DEFAULT,
    SPERLING_WINDOW_DEFAULT_S,
)
from monorail_env.metrics.summary import summarize_run, summary_to_markdown

PARQUET_SUFFIXES = (".parquet", ".pq")
CSV_SUFFIXES = (".csv",)


def read_run(path: str | Path) -> pd.DataFrame:
    """Read a recorded run from CSV or Parquet (chosen by file suffix)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_dir():
        raise ValueError(f"run file {str(p)!r} is a directory; a CSV or Parquet file is needed")
    if not p.is_file():
        raise ValueError(f"run file {str(p)!r} does not exist; a CSV or Parquet file is needed")
    if suffix in PARQUET_SUFFIXES:
        return pd.read_parquet(p)
    if suffix in CSV_SUFFIXES:
        return pd.read_csv(p)
    raise ValueError(
        f"run file {str(p)!r} has suffix {suffix!r}; one of {CSV_SUFFIXES + PARQUET_SUFFIXES} is needed"
    )


def _write_atomically(outputs: dict[Path, str]) -> None:
    """Write every text, all or none: each goes to a temp file beside its target, then the targets are
    replaced together; if any replacement fails, those already replaced get their old contents back.

    Why: a crash, a full disk or a target that cannot be replaced (e.g. a folder of that name) must
    never leave a truncated summary or a new CSV beside an old Markdown. New files get the user's
    umask, as a plain ``open`` would give them.
    """
    for target in outputs:
        if target.is_dir():
            raise IsADirectoryError(f"{str(target)!r} is a directory; nothing was written")
    umask = os.umask(0)
    os.umask(umask)
    staged: list[tuple[str, Path]] = []
    replaced: list[tuple[Path, str | None]] = []  # (target, backup of its old contents or None)
    try:
        for target, text in outputs.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
            staged.append((tmp, target))
            os.fchmod(fd, 0o666 & ~umask)
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        try:
            for tmp, target in staged:
                backup = None
                if target.exists():
                    fd, backup = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent)
                    os.close(fd)
                    os.replace(target, backup)
                replaced.append((target, backup))
                os.replace(tmp, target)
        except OSError:
            for target, backup in reversed(replaced):
                if backup is not None:
                    os.replace(backup, target)
                elif target.exists():
                    target.unlink()
            replaced.clear()
            raise
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                os.unlink(tmp)
        for _, backup in replaced:
            if backup is not None and os.path.exists(backup):
                os.unlink(backup)


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``monorail metrics``."""
    parser = argparse.ArgumentParser(
        prog="monorail metrics",
        description=(
            "Ride comfort (Sperling, ISO 2631-1, EN 12299) and overturning indices of a recorded run."
        ),
    )
    parser.add_argument("run", help="recorded run, .csv or .parquet, with a time_s column")
    parser.add_argument("--out", required=True, help="output folder for summary.csv and summary.md")
    parser.add_argument(
        "--window-s",
        type=float,
        default=SPERLING_WINDOW_DEFAULT_S,
        help=f"Sperling window length in s (default {SPERLING_WINDOW_DEFAULT_S:g})",
    )
    parser.add_argument(
        "--overlap",
        type=float,
        default=SPERLING_OVERLAP_DEFAULT,
        help=f"Sperling window overlap fraction in [0, 1) (default {SPERLING_OVERLAP_DEFAULT:g})",
    )
    parser.add_argument(
        "--f-max-hz",
        type=float,
        default=SPERLING_F_MAX_DEFAULT_HZ,
        help=f"highest Sperling spectral line in Hz (default {SPERLING_F_MAX_DEFAULT_HZ:g})",
    )
    parser.add_argument(
        "--mtvv-tau-s",
        type=float,
        default=MTVV_INTEGRATION_TIME_S,
        help=f"ISO 2631-1 running r.m.s. integration time in s (default {MTVV_INTEGRATION_TIME_S:g})",
    )
    parser.add_argument(
        "--block-s",
        type=float,
        default=EN12299_BLOCK_S,
        help=f"EN 12299 r.m.s. block length in s (default {EN12299_BLOCK_S:g})",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``monorail metrics``; returns the process exit status."""
    args = build_parser().parse_args(argv)
    out_dir = Path(args.out)
    try:
        run = read_run(args.run)
        summary = summarize_run(
            run,
            window_s=args.window_s,
            overlap=args.overlap,
            sperling_f_max_hz=args.f_max_hz,
            mtvv_tau_s=args.mtvv_tau_s,
            en12299_block_s=args.block_s,
        )
    except (ValueError, OSError, ImportError) as exc:
        print(f"monorail metrics: error: {exc}", file=sys.stderr)
        return 1
    markdown = summary_to_markdown(summary, title=f"Run summary: {Path(args.run).name}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        _write_atomically(
            {out_dir / "summary.csv": summary.to_csv(index=False), out_dir / "summary.md": markdown}
        )
    except OSError as exc:
        print(f"monorail metrics: error: cannot write to {str(out_dir)!r}: {exc}", file=sys.stderr)
        return 1
    print(markdown, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
