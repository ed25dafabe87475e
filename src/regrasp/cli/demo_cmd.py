"""`regrasp demo [--out DIR] [--scale small|paper|paper-cpu]`: collect, train, calibrate,
evaluate, analyse, record and report, in one run folder."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, add_world, claim, world_config
from regrasp.pipeline.demo import SCALES


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="the whole pipeline end to end, with a report")
    p.add_argument("--out", type=Path, default=Path("runs/demo"), help="run folder (runs/demo)")
    p.add_argument(
        "--scale",
        default="small",
        choices=list(SCALES),
        help="small: the recipe at its demo scale, about 15-17 min on 2 CPU cores; paper: the "
        "paper's protocol and sizes (a GPU); paper-cpu: the same with the cpu network",
    )
    add_world(p)
    p.add_argument("--no-progress", action="store_true")
    add_force(p)
    p.set_defaults(run=run, kept="finished stages are kept; the same command resumes")


def run(args) -> int:
    from regrasp.pipeline.demo import run_demo

    sim = world_config(args)
    claim(args, "demo")
    page = run_demo(args.out, args.scale, progress=not args.no_progress, sim=sim)
    print(f"wrote {page} and {page.with_suffix('.md')}")
    return 0
