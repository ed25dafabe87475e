"""`regrasp compare A B [--json FILE]`: A's success minus B's on the same placements."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "compare", help="paired difference of two evaluations (same objects, seed, placements)"
    )
    p.add_argument("a", type=Path, help="evaluation folder (from `regrasp evaluate`)")
    p.add_argument("b", type=Path, help="evaluation folder on the same objects and seed")
    p.add_argument("--json", type=Path, default=None, help="write the figures here too")
    p.set_defaults(run=run)


def run(args) -> int:
    import json

    from regrasp import fileio
    from regrasp.evaluate.compare import difference_line, paired_difference

    d = paired_difference(args.a, args.b)
    if args.json is not None:
        fileio.write_text(args.json, json.dumps(d, indent=2))
    print(difference_line(d))
    return 0
