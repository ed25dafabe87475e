"""`regrasp compare A B [--and A2 B2 ...] [--json FILE]`: A's success minus B's on the same
placements; with more pairs (one a training), the mean of their differences."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "compare", help="paired difference of two evaluations (same objects, seed, placements)"
    )
    p.add_argument("a", type=Path, help="evaluation folder (from `regrasp evaluate`)")
    p.add_argument("b", type=Path, help="evaluation folder on the same objects and seed")
    p.add_argument(
        "--and",
        dest="more",
        nargs=2,
        type=Path,
        action="append",
        default=[],
        metavar=("A", "B"),
        help="one more pair on the same placements (e.g. another training of each option): "
        "the mean of the pairs' differences, placement by placement",
    )
    p.add_argument("--json", type=Path, default=None, help="write the figures here too")
    p.set_defaults(run=run)


def run(args) -> int:
    import json

    from regrasp import fileio
    from regrasp.evaluate.compare import difference_line, paired_difference, pooled_difference

    if args.more:
        d = pooled_difference([(args.a, args.b), *map(tuple, args.more)])
    else:
        d = paired_difference(args.a, args.b)
    if args.json is not None:
        fileio.write_text(args.json, json.dumps(d, indent=2))
    print(difference_line(d))
    return 0
