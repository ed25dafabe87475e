"""`regrasp recipe --evaluate`'s measurement in shares, one process each, to use more cores.

    python experiments/recipe_measure_shares.py RUN A &    # then B and C, each its own process
    python experiments/recipe_measure_shares.py RUN B &
    regrasp recipe --out RUN --scale full --evaluate       # afterwards: keeps every stage,
                                                           # writes table2.md and the pairs

RUN is a finished `regrasp recipe --out RUN --scale full` build. Each share runs the recipe's
own measurement stages (`pipeline.recipe`: the same code, seeds and outputs) on disjoint jobs,
recording its stage times in RUN/measure_SHARE.json; no two shares touch one folder, and the
vision evaluations come after share A's vision training. The recipe's full-scale measurement
of docs/results/recipe_full ran this way (A, B; C took share A's last job once B was done).
"""

from __future__ import annotations

import sys
from pathlib import Path

from regrasp.pipeline.recipe import MEASURED, Recipe, _Table2, recipe_scale, table2_sets
from regrasp.pipeline.stages import Stages
from regrasp.sim.config import SimConfig

SHARES = {
    "A": [
        "train_vision",
        ("recipe", "easy"),
        ("recommended", "easy"),
        ("vision", "easy"),
        ("cylinder", "easy"),
        ("vision", "hard"),
        ("cylinder", "hard"),
    ],
    "B": [
        "oracle",
        ("recipe", "hard"),
        ("recommended", "hard"),
        ("recipe", "rulebook"),
        ("recommended", "rulebook"),
        ("cylinder", "rulebook"),
    ],
    "C": [("vision", "rulebook")],  # after A's vision training
}


def main(out: Path, share: str) -> None:
    scale, sim = recipe_scale("full"), SimConfig()
    stages = Stages(out, scale, print, sim, meta_path=out / f"measure_{share}.json", label=share)
    table2 = _Table2(Recipe(out, scale, sim, False, print, stages=stages), 20, table2_sets())
    sets = {Path(s).stem: s for s in table2.sets}
    columns = {c: (model, recipe) for c, model, recipe in MEASURED}
    for job in SHARES[share]:
        if job == "train_vision":
            table2.train_vision()
        elif job == "oracle":
            table2.oracle()
        else:
            column, set_name = job
            table2.evaluate(column, *columns[column], sets[set_name])


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2])
