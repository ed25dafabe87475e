"""`regrasp` console command: one subcommand per stage."""

from __future__ import annotations

import argparse
import sys

import regrasp  # noqa: F401  (sets MUJOCO_GL first)
from regrasp.cli import (
    analyze_cmd,
    collect_cmd,
    crossval_cmd,
    dataset_cmd,
    demo_cmd,
    evaluate_cmd,
    min_force_cmd,
    objects_cmd,
    plan_bench_cmd,
    record_cmd,
    report_cmd,
    sim_demo,
    train_cmd,
)
from regrasp.data.shards import DatasetError
from regrasp.sim.objects import ObjectSpecError
from regrasp.train.checkpoint import CheckpointError

COMMANDS = (
    objects_cmd,
    sim_demo,
    collect_cmd,
    dataset_cmd,
    evaluate_cmd,
    train_cmd,
    crossval_cmd,
    plan_bench_cmd,
    report_cmd,
    min_force_cmd,
    record_cmd,
    analyze_cmd,
    demo_cmd,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="regrasp", description=__doc__)
    parser.add_argument("--version", action="version", version=regrasp.__version__)
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (
        ObjectSpecError,
        DatasetError,
        CheckpointError,
        KeyError,
        ValueError,
        FileNotFoundError,
        FileExistsError,
    ) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"regrasp {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
