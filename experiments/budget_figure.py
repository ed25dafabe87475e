"""The learning curve of the equal-budget comparison (docs/experiment_log.md), from its sources.

    python experiments/budget_figure.py runs/budget runs/budget30 \
        [--out docs/figures/branch_budget.png]

Each source is an `experiments/branch_budget.sh` folder, an `experiments/onpolicy_rounds.sh`
folder or a .json file of points (as --json writes them); `regrasp.evaluate.learning_curve`
reads them.
Prints the points as a Markdown table. `regrasp report FOLDER` puts the same figure and table
into a budget or rounds folder's report.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from regrasp.evaluate.learning_curve import curves_of, markdown, plot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sources", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/figures/branch_budget.png"))
    parser.add_argument("--json", type=Path, default=None, help="write the points here too")
    args = parser.parse_args()
    curves = curves_of(args.sources)
    if args.json is not None:
        args.json.write_text(json.dumps(curves, indent=2))
    print(markdown(curves), end="")
    print(f"wrote {plot(curves, args.out)}")


if __name__ == "__main__":
    main()
