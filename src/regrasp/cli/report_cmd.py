"""`regrasp report RUN_DIR`: report.md and report.html of a run folder."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("report", help="write RUN_DIR/report.md and report.html")
    p.add_argument("run_dir", type=Path)
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp.pipeline.report import write_report

    md, page = write_report(args.run_dir)
    print(f"wrote {md} and {page}")
    return 0
