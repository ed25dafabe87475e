"""`regrasp results RUN_DIR... [--out FILE.md]`: the results tables of run folders."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("results", help="Table 2 and minimum-force tables from run folders")
    p.add_argument("run_dirs", nargs="+", type=Path, help="evaluation, min-force or demo folders")
    p.add_argument("--out", type=Path, default=None, help="write the Markdown here too")
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp import fileio
    from regrasp.evaluate.results import results_markdown

    text = results_markdown(args.run_dirs)
    if args.out is not None:
        fileio.write_text(args.out, text)
    print(text, end="")
    return 0
