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
    oracle_cmd,
    plan_bench_cmd,
    record_cmd,
    report_cmd,
    sim_demo,
    train_cmd,
)
from regrasp.errors import ConfigError, RegraspError

COMMANDS = (
    objects_cmd,
    sim_demo,
    collect_cmd,
    dataset_cmd,
    evaluate_cmd,
    oracle_cmd,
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


def _flag(parser: argparse.ArgumentParser, command: str, param: str) -> str:
    """The command-line spelling of a library parameter (``trials`` -> ``--trials``) when the
    command has that option, else the parameter's own name."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for action in sub.choices[command]._actions:
        if action.dest == param:
            return max(action.option_strings, key=len) if action.option_strings else param
    return param


def main(argv: list[str] | None = None) -> int:
    """Expected failures (bad input, unusable files; ``RegraspError`` and missing or existing
    files) are reported in one line with exit status 2; anything else is a bug and raises."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except ConfigError as exc:
        flag = _flag(parser, args.command, exc.param)
        print(f"regrasp {args.command}: error: {flag} {exc.problem}", file=sys.stderr)
    except (RegraspError, FileNotFoundError, FileExistsError) as exc:
        print(f"regrasp {args.command}: error: {exc}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
