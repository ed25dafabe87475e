"""`regrasp analyze --model DIR [--no-pose DIR] [--episodes FILE ...] --out DIR`: the paper's
figures about what the model learned (force and height sweeps, action histograms, move-down
examples)."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, claim


def add_parser(sub) -> None:
    p = sub.add_parser("analyze", help="figures of what the learned model does")
    p.add_argument(
        "--model",
        type=Path,
        default=None,
        help="a `regrasp train` folder: force and height sweeps on its held-out data",
    )
    p.add_argument(
        "--no-pose",
        type=Path,
        default=None,
        help="a no_pose model folder: the most/least move-down examples",
    )
    p.add_argument(
        "--episodes",
        type=Path,
        nargs="*",
        default=None,
        help="episodes.jsonl files of `regrasp evaluate`: action histograms",
    )
    p.add_argument("--policy-name", default="tactile_vision", help="for the histogram title")
    p.add_argument("--out", type=Path, required=True)
    add_force(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp.evaluate.analyses import run_analyses

    claim(args, "analysis")
    results = run_analyses(args.out, args.model, args.no_pose, args.episodes, args.policy_name)
    for name in results:
        print(f"wrote {args.out / (name + '.png')}")
    print(f"numbers in {args.out / 'analyses.json'}")
    return 0
