"""`regrasp recipe`: the project's best model in one resumable command.

The recipe (docs/experiment_log.md, "Repeated on-policy rounds"): random first grasps on the
``train`` objects, each state branched into ``branches`` counterfactual regrasps, and the
paper's network trained on them; then ``rounds`` times, the states the latest model's own
policy reaches (after 1-11 of its closes), branched the same way, and a model trained from
scratch on all the data so far, the last one longer. Every model validates on fold 0 of 5
object folds. A stage whose output is complete is kept, so the same command continues an
interrupted build; its wall time goes to ``recipe.json``, the summary to ``recipe.md``.

RUN/data_r0 .. data_rR     the collections (COMPLETE when their stage finished)
RUN/models/r0 .. rR        the models (checkpoint.pt, metrics.json, ...); rR is the recipe's
RUN/models/teacher, student   then the privileged teacher and its student (pipeline.ceiling)
RUN/recipe.json recipe.md  stage times, the scale and the world; the summary
RUN/models/vision, table2/, oracle/, table2.md   with --evaluate: the measurement
                           (pipeline.measure)
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from regrasp import fileio
from regrasp.errors import ConfigError, check_count
from regrasp.pipeline.ceiling import (
    STUDENT_MODEL,
    STUDENT_ORACLE,
    TEACHER_MODEL,
    build_teacher_and_student,
)
from regrasp.pipeline.layout import DONE_FILE
from regrasp.pipeline.stages import Stages
from regrasp.sim.config import SimConfig

META_FILE = "recipe.json"
SUMMARY_FILE = "recipe.md"
TABLE2_FILE = "table2.md"
VARIANT = "tactile_vision"  # the paper's network


@dataclass(frozen=True)
class RecipeScale:
    """How big each stage of the recipe is."""

    name: str
    states0: int  # random first grasps, each branched ``branches`` ways
    round_states: int  # states the latest model's policy reaches, per on-policy round
    rounds: int  # on-policy rounds after the first collection
    iterations: int  # training iterations of every model but the last
    final_iterations: int  # of the last model
    branches: int = 16  # labelled regrasps per state
    preset: str = "cpu"  # the network's preset
    folds: int = 5  # every model validates on fold 0 of this many object folds
    seed: int = 11  # the first collection's seed; round r's is seed + r
    threads: int = 2  # PyTorch threads of every training (the weights depend on it)
    workers: int = 2  # collection processes
    objects: str = "train"  # the object set the robot collects on
    oracle_actions: int = 40  # the measurement's replayed regrasps per start

    def __post_init__(self) -> None:
        for name in ("states0", "round_states", "iterations", "final_iterations", "branches"):
            check_count(name, getattr(self, name), 1, 10_000_000)
        check_count("rounds", self.rounds, 0, 100)


RECIPE_SCALES = {
    # 600 + 3 x 160 states, 16 branches each: 67.9-78.5 min on an AVX2 EPYC
    # (docs/experiment_log.md, "Repeated on-policy rounds")
    "full": RecipeScale("full", 600, 160, 3, 1000, 3000),
    # a fifth of the labelled regrasps, one round: 13.5 min on an AVX2 EPYC
    # (docs/experiment_log.md, "A demo scale of the recipe")
    "demo": RecipeScale("demo", 160, 48, 1, 400, 1000),
    # the teacher-student recipe: the full scale's first collection (600 states), no
    # on-policy round, the paper's network and the student each 3,000 iterations on it
    # (docs/model.md, "The learnable ceiling")
    "student": RecipeScale("student", 600, 160, 0, 3000, 3000),
}


def recipe_scale(scale: str | RecipeScale | dict) -> RecipeScale:
    """A scale by name, as it is, or as a run's JSON record holds it."""
    if isinstance(scale, RecipeScale):
        return scale
    if isinstance(scale, dict):
        return RecipeScale(**scale)
    if scale not in RECIPE_SCALES:
        raise ConfigError("scale", f"must be one of {', '.join(RECIPE_SCALES)}, got {scale!r}")
    return RECIPE_SCALES[scale]


class Recipe:
    """The recipe's stages over one run folder."""

    def __init__(
        self,
        out: Path,
        scale: RecipeScale,
        sim: SimConfig,
        progress: bool,
        log,
        stages: Stages | None = None,
        final_model: str | None = None,
    ):
        """``stages``: another run's stages to record into (the demo's; default: the
        recipe's own, ``recipe.json``); ``final_model``: the last model's folder name under
        ``models/`` (default ``rR``)."""
        self.out, self.s, self.sim, self.progress = out, scale, sim, progress
        self.final_model = final_model
        self.stages = stages or Stages(
            out, scale, log, sim, meta_path=out / META_FILE, label="recipe"
        )

    def data(self, r: int) -> Path:
        return self.out / f"data_r{r}"

    def model(self, r: int) -> Path:
        if r == self.s.rounds and self.final_model:
            return self.out / "models" / self.final_model
        return self.out / "models" / f"r{r}"

    def build(self) -> list[Path]:
        """Every collection and training, in order; returns the data folders."""
        for r in range(self.s.rounds + 1):
            self.collect(r)
            self.train(r)
        return [self.data(r) for r in range(self.s.rounds + 1)]

    def collect(self, r: int) -> None:
        from regrasp.collect.protocol import CollectConfig, OnPolicyConfig
        from regrasp.collect.workers import collect
        from regrasp.sim.objects import load_object_set

        s, folder = self.s, self.data(r)
        on_policy, factory = None, None
        if r > 0:
            from regrasp.model.checkpoint import checkpoint_sha256
            from regrasp.policy.build import on_policy_factory
            from regrasp.policy.config import recipe

            checkpoint = str(self.model(r - 1))
            on_policy = OnPolicyConfig(
                checkpoint=checkpoint,
                checkpoint_sha256=checkpoint_sha256(checkpoint),
                policy=recipe("paper").to_dict(),
            )
            factory = on_policy_factory(on_policy)
        cfg = CollectConfig(
            objects=s.objects,
            seed=s.seed + r,
            on_policy=on_policy,
            branches=s.branches,
            sim=self.sim,
        )
        trials = s.states0 if r == 0 else s.round_states

        def run() -> None:
            collect(
                load_object_set(s.objects),
                trials,
                folder,
                cfg,
                workers=s.workers,
                progress=self.progress,
                policy_factory=factory,
            )
            fileio.write_text(folder / DONE_FILE, f"{trials} states\n")

        self.stages.run(f"collect_r{r}", folder / DONE_FILE, run)

    def train(self, r: int) -> None:
        s = self.s
        iterations = s.final_iterations if r == s.rounds else s.iterations
        data = [self.data(k) for k in range(r + 1)]
        self.train_model(f"train_r{r}", VARIANT, self.model(r), iterations, data)

    def train_model(
        self,
        stage: str,
        variant: str,
        folder: Path,
        iterations: int,
        data: list[Path],
        teacher: str = "",
    ) -> None:
        """One training of the recipe's schedule (fold 0 of its folds, its threads), resumed
        from its checkpoint when one is there; with ``teacher``, a student of it."""
        from dataclasses import replace

        from regrasp.train.config import train_config
        from regrasp.train.loop import train

        s = self.s
        cfg = replace(train_config(s.preset, iterations, threads=s.threads), teacher=teacher)

        def run() -> None:
            resume = (folder / "checkpoint.pt").exists()
            train(
                data,
                folder,
                variant,
                s.preset,
                cfg,
                s.folds,
                0,
                resume=resume,
                progress=self.progress,
            )

        self.stages.run(stage, folder / "metrics.json", run)

    def summary(self) -> str:
        """recipe.md: every stage's minutes, each model's validation figures."""
        meta = json.loads((self.out / META_FILE).read_text())
        times = {k: v["seconds"] for k, v in meta["stages"].items()}
        lines = [
            f"# The recipe at scale {self.s.name!r} ({self.sim.open_loop.world} world)",
            "",
            "| model | data | validation accuracy (chance) | AUC | within-state AUC |",
            "|---|---|---|---|---|",
        ]
        last = f"data_r0..r{self.s.rounds}"
        models = [(self.model(r), f"data_r0..r{r}") for r in range(self.s.rounds + 1)]
        models += [(self.out / "models" / n, last) for n in (TEACHER_MODEL, STUDENT_MODEL)]
        for folder, data in models:
            if not (folder / "metrics.json").is_file():
                continue
            m = json.loads((folder / "metrics.json").read_text())
            lines.append(
                f"| models/{folder.name} | {data} | {m['val_accuracy']:.1%} ({m['chance']:.1%}) "
                f"| {m['val_auc']:.3f} | {m['val_within_state_auc']:.3f} |"
            )
        total = sum(times.values())
        lines += [
            "",
            "Stage wall times (min), as recorded when each ran: "
            + ", ".join(f"{k} {v / 60:.1f}" for k, v in times.items())
            + f"; in all {total / 60:.1f} min.",
            "",
            f"The paper's network on all the data: `{self.model(self.s.rounds)}`; its student "
            f"(the recipe's model): `{self.out / 'models' / STUDENT_MODEL}`.",
        ]
        return "\n".join(lines) + "\n"


def run_recipe(
    out: str | Path,
    scale: str | RecipeScale = "full",
    sim: SimConfig | None = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
    grasps: int | None = None,
    sets: tuple[str, ...] | None = None,
) -> Path:
    """Build (or continue) the recipe in ``out`` in the world ``sim`` (default: the default
    world); with ``grasps``, measure it too (``table2.md``: Table 2 on ``sets``, default
    ``TABLE2_SETS``, at ``grasps`` per object). Returns the recipe's model folder: the
    student."""
    from regrasp.pipeline.measure import Table2

    scale = recipe_scale(scale)
    recipe = Recipe(Path(out), scale, sim or SimConfig(), progress, log)
    table2 = None if grasps is None else Table2(recipe, grasps, sets or table2_sets())
    recipe.build()
    student = build_teacher_and_student(recipe)
    fileio.write_text(Path(out) / SUMMARY_FILE, recipe.summary())
    if table2 is not None:
        table2.train_vision()
        for set_name in table2.sets:
            for policy, model, recipe_name in table2.measured:
                table2.evaluate(policy, model, recipe_name, set_name)
        table2.oracle()
        table2.oracle(student, STUDENT_ORACLE)
        fileio.write_text(Path(out) / TABLE2_FILE, table2.summary())
    return student


def table2_sets() -> tuple[str, ...]:
    """easy, hard and, in a source checkout, the rule-book objects (docs/objects)."""
    rulebook = Path(__file__).resolve().parents[3] / "docs" / "objects" / "rulebook.yaml"
    return ("easy", "hard", *((str(rulebook),) if rulebook.is_file() else ()))
