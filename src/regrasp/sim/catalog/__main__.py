"""``python -m regrasp.sim.catalog [--assets DIR] [--rulebook FILE]``: write the built-in
object sets (train, easy, hard: YAML and meshes) and the rule-book objects' file."""

from __future__ import annotations

import argparse
from pathlib import Path

from regrasp.sim.catalog.rulebook import RULEBOOK, write_rulebook
from regrasp.sim.catalog.sets import ASSETS, write_builtin_sets


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m regrasp.sim.catalog", description=__doc__)
    p.add_argument("--assets", type=Path, default=ASSETS, help=f"default: {ASSETS}")
    p.add_argument("--rulebook", type=Path, default=RULEBOOK, help=f"default: {RULEBOOK}")
    args = p.parse_args(argv)
    write_builtin_sets(args.assets)
    write_rulebook(args.rulebook)
    print(f"wrote {args.assets}/{{train,easy,hard}}.yaml, meshes/ and {args.rulebook}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
