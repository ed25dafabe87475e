"""The recipe's measurement (`regrasp recipe --evaluate`): Table 2 of its models, paired.

RUN/models/vision, table2/, oracle/, table2.md: see ``pipeline.recipe``.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from regrasp import fileio
from regrasp.errors import check_count
from regrasp.pipeline.ceiling import (
    STUDENT_MEASURED,
    STUDENT_ORACLE,
    STUDENT_PAIRS,
    student_lines,
)

if TYPE_CHECKING:
    from regrasp.pipeline.recipe import Recipe

# The measurement's policies: (column, model or None for the cylinder, policy recipe)
MEASURED = (
    ("recipe", "model", "paper"),
    ("recommended", "model", "recommended"),
    ("vision", "vision", "paper"),
    ("cylinder", None, "paper"),
)


class Table2:
    """The recipe's measurement: Table 2 of its model with the paper's policy recipe and the
    recommended one, a vision-only model trained on the same data and the cylinder baseline on
    the same placements (seed 0, ``grasps`` per object), their paired differences, and the
    model's counterfactual replay (one start per object of every set, ``oracle_actions``
    regrasps)."""

    def __init__(self, recipe: Recipe, grasps: int, sets: tuple[str, ...]):
        self.r, self.grasps, self.sets = recipe, check_count("grasps", grasps, 1, 10_000), sets
        self.model = recipe.model(recipe.s.rounds)
        self.measured = (*MEASURED, *STUDENT_MEASURED)

    def folder(self, policy: str, set_name: str) -> Path:
        return self.r.out / "table2" / policy / Path(set_name).stem

    def train_vision(self) -> None:
        s = self.r.s
        data = [self.r.data(k) for k in range(s.rounds + 1)]
        folder = self.r.out / "models" / "vision"
        self.r.train_model("train_vision", "vision", folder, s.final_iterations, data)

    def checkpoint(self, model: str | None) -> Path | None:
        if model is None:
            return None
        return self.model if model == "model" else self.r.out / "models" / model

    def evaluate(self, policy: str, model: str | None, recipe_name: str, set_name: str) -> None:
        from regrasp.evaluate.run import evaluate, write_run_config
        from regrasp.policy.build import build_policy
        from regrasp.policy.config import recipe
        from regrasp.sim.objects import load_object_set

        checkpoint = self.checkpoint(model)
        folder, config, sim = self.folder(policy, set_name), recipe(recipe_name), self.r.sim

        def run() -> None:
            kind = "cylinder" if checkpoint is None else "learned"
            pol = build_policy(None if checkpoint is None else str(checkpoint), config, kind)
            objects = load_object_set(set_name)
            evaluate(
                objects,
                set_name,
                pol,
                folder,
                self.grasps,
                0,
                config.max_regrasps,
                progress=self.r.progress,
                sim=sim,
            )
            arguments = {
                "policy": kind,
                "checkpoint": None if checkpoint is None else str(checkpoint),
                "recipe": recipe_name,
                "objects": set_name,
                "trials": self.grasps,
                "seed": 0,
                "sim_config": None,
                "world": sim.open_loop.world,
                "calibration_seed": sim.open_loop.calibration_seed,
            }
            write_run_config(folder, arguments, config if checkpoint else None, policy_name=policy)

        self.r.stages.run(f"evaluate {policy} {Path(set_name).stem}", folder / "metrics.json", run)

    def oracle(self, model: Path | None = None, name: str = "oracle") -> None:
        from regrasp.evaluate.oracle import OracleConfig, run_oracle
        from regrasp.model.checkpoint import checkpoint_sha256
        from regrasp.policy.build import checked_learned_policy
        from regrasp.policy.config import recipe
        from regrasp.sim.objects import load_object_set

        folder, policy, model = self.r.out / name, recipe("paper").to_dict(), model or self.model
        sha, world = checkpoint_sha256(model), self.r.sim.open_loop
        cfg = OracleConfig(
            starts=1,
            actions=self.r.s.oracle_actions,
            checkpoint=str(model),
            checkpoint_sha256=sha,
            policy=policy,
            world=world.world,
            calibration_seed=world.calibration_seed,
        )
        factory = partial(checked_learned_policy, str(model), sha, policy)
        sets = {name: load_object_set(name) for name in self.sets}
        self.r.stages.run(
            name,
            folder / "oracle.json",
            lambda: run_oracle(sets, cfg, folder, 1, factory, progress=self.r.progress),
        )

    def summary(self) -> str:
        """table2.md: each set's three policies and the paired differences."""
        from regrasp.evaluate.compare import difference_line, paired_difference

        lines = [
            f"# Table 2 of the recipe's model ({self.grasps} grasps per object, paired)",
            "",
            "| objects | the recipe's model | the same, recommended policy | vision, same data "
            "| cylinder | student | teacher (the ceiling) |",
            "|---|---|---|---|---|---|---|",
        ]
        diffs = []
        for set_name in self.sets:
            rates = []
            for policy, _, _ in self.measured:
                m = json.loads((self.folder(policy, set_name) / "metrics.json").read_text())
                rates.append(f"{m['overall']['set_average']:.1%}")
            lines.append(f"| {Path(set_name).stem} | " + " | ".join(rates) + " |")
            pairs = (("recipe", "cylinder"), ("recipe", "vision"), ("recommended", "cylinder"))
            for a, b in (*pairs, *STUDENT_PAIRS):
                d = paired_difference(self.folder(a, set_name), self.folder(b, set_name))
                fileio.write_text(
                    self.r.out / "table2" / f"{a}_minus_{b}_{Path(set_name).stem}.json",
                    json.dumps(d, indent=2),
                )
                named = {**d, "objects": Path(set_name).stem}  # a path reads as its file name
                diffs.append(f"- {a} minus {b}, " + difference_line(named))
        oracle = json.loads((self.r.out / "oracle" / "oracle.json").read_text())["sets"]
        lines += ["", *diffs, ""]
        lines += [
            f"- replay, {Path(k).stem}: first choice {v['policy_choice']:.1%}, best of "
            f"{self.r.s.oracle_actions} "
            f"{v['best_of_k']:.1%}, regret {100 * v['regret']:.1f}"
            for k, v in oracle.items()
        ]
        student = json.loads((self.r.out / STUDENT_ORACLE / "oracle.json").read_text())["sets"]
        return "\n".join([*lines, *student_lines(self, student)]) + "\n"
