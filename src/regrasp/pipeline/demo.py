"""`regrasp demo`: the whole pipeline in one command, into one run folder with a report.

Stages: the data and the tactile+vision model (``small``: the recipe at its demo scale,
``regrasp.pipeline.recipe``: random states branched 16 ways, an on-policy round, the paper's
network; the paper scales: the paper's protocol, one random regrasp a trial) -> the
vision-only and no-pose models on the same data, validated on held-out objects -> evaluate
tactile+vision vs vision vs the cylinder baseline on ``easy`` and ``hard`` objects (Table 2)
-> [paper scale: an on-policy round, retraining, ``hard`` again] -> the minimum-force
experiment -> the analyses figures -> one recorded episode -> ``report.md``/``report.html``.

A stage whose output is complete is kept (re-running continues an interrupted demo); a run
folder made at another scale is refused. Per-stage wall times go to ``demo.json``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from regrasp import fileio
from regrasp.errors import ConfigError
from regrasp.pipeline.layout import DONE_FILE, ROUND2_SET, RunLayout
from regrasp.pipeline.recipe import Recipe, RecipeScale, recipe_scale
from regrasp.pipeline.stages import Stages
from regrasp.sim.config import SimConfig


@dataclass(frozen=True)
class DemoScale:
    """How big each stage is. ``None`` object lists mean the whole set."""

    name: str
    train_trials: int  # self-supervised trials on the train objects (paper: 6,450; 0: recipe)
    preset: str  # model preset
    iterations: int | None  # training iterations (None: the preset's)
    no_pose_iterations: int | None  # the no_pose model serves one analysis figure only
    folds: int  # models are validated on fold 0 of this many object folds (unseen objects)
    easy_objects: tuple[str, ...] | None
    hard_objects: tuple[str, ...] | None
    eval_trials: int  # per object and policy (paper: about 10)
    min_force_trials: int  # per objective (paper: 100)
    on_policy_trials: int  # second round, then retrain and evaluate hard again (0: skip)
    workers: int = 0  # collection processes (0: all cores)
    seed: int = 0
    # the recipe's scale that builds the data and the tactile+vision model instead of
    # ``train_trials`` random trials (``pipeline.recipe.RECIPE_SCALES``)
    recipe: str | RecipeScale | None = None
    evaluations: tuple[tuple[str, str], ...] = ()  # (model or cylinder, recipe); () all

    def collect_workers(self) -> int:
        return self.workers or max(1, os.cpu_count() or 1)


SCALES: dict[str, DemoScale] = {
    # The recipe at its demo scale, every easy and hard object at 3 grasps, the paper's
    # planner against vision and the cylinder (docs/evaluate.md, "The demo": each stage).
    "small": DemoScale(
        name="small",
        train_trials=0,
        preset="cpu",
        iterations=1000,  # the vision model's, as the recipe's final model's
        no_pose_iterations=400,
        folds=5,
        easy_objects=None,
        hard_objects=None,
        eval_trials=3,
        min_force_trials=20,
        on_policy_trials=0,
        recipe="demo",
        evaluations=(("tactile_vision", "paper"), ("vision", "paper"), ("cylinder", "paper")),
    ),
    # The paper's sizes: 6,450 trials, the ResNet-50 network for 9,000 iterations (a GPU),
    # all 11 + 11 test objects, 100 minimum-force grasps, ~8,500 on-policy trials (25,404
    # examples in the paper) and retraining before the hard objects.
    "paper": DemoScale(
        name="paper",
        train_trials=6450,
        preset="paper",
        iterations=None,
        no_pose_iterations=None,
        folds=5,
        easy_objects=None,
        hard_objects=None,
        eval_trials=10,
        min_force_trials=100,
        on_policy_trials=8468,
    ),
    # The paper's data sizes and schedule (9,000 iterations of batch 16) with the cpu preset:
    # two CPU cores. About 2.6 h in all (docs/experiment_log.md, "The end-to-end demo"); every
    # stage resumes where it stopped.
    "paper-cpu": DemoScale(
        name="paper-cpu",
        train_trials=6450,
        preset="cpu",
        iterations=9000,
        no_pose_iterations=9000,
        folds=5,
        easy_objects=None,
        hard_objects=None,
        eval_trials=10,
        min_force_trials=100,
        on_policy_trials=8468,
    ),
}

LEARNED = ("tactile_vision", "vision")
POLICY = "tactile_vision"  # the model of the on-policy round, minimum force, analyses, video
# What Table 2 compares, per object set: (model or "cylinder", recipe), the paper's first.
EVALUATIONS = (
    ("tactile_vision", "paper"),
    ("tactile_vision", "recommended"),
    ("vision", "paper"),
    ("cylinder", "paper"),
)
VARIANTS = (*LEARNED, "no_pose")
MIN_FORCE_OBJECT = ("easy", "green_tea_cup")
RECORD_OBJECT = ("easy", "green_tea_cup")


def _objects(set_name: str, names: tuple[str, ...] | None):
    from regrasp.sim.objects import load_object_set

    objects = load_object_set(set_name)
    return objects if names is None else objects.subset(names)


class _Demo:
    """The demo's stages over one run folder (each a closure for ``Stages.run``)."""

    def __init__(
        self,
        out: Path,
        scale: DemoScale,
        progress: bool,
        log: Callable[[str], None],
        sim: SimConfig,
    ):
        from regrasp.collect.protocol import CollectConfig

        self.run = RunLayout(out)
        self.s, self.progress, self.sim = scale, progress, sim
        self.stages = Stages(out, scale, log, sim)
        self.collect_cfg = CollectConfig(objects="train", seed=scale.seed, sim=sim)

    def build(self) -> list[Path]:
        """The data and, with a recipe, the tactile+vision model; returns the data folders."""
        if self.s.recipe is None:
            self.collect(self.run.data, self.collect_cfg, self.s.train_trials)
            return [self.run.data]
        recipe = Recipe(
            self.run.root,
            recipe_scale(self.s.recipe),
            self.sim,
            self.progress,
            self.stages.log,
            stages=self.stages,
            final_model=POLICY,
        )
        return recipe.build()

    def collect(self, folder: Path, cfg, trials: int, policy_factory=None) -> None:
        from regrasp.collect.workers import collect

        def run() -> None:
            collect(
                _objects("train", None),
                trials,
                folder,
                cfg,
                workers=self.s.collect_workers(),
                progress=self.progress,
                policy_factory=policy_factory,
            )
            fileio.write_text(folder / DONE_FILE, f"{trials} trials\n")

        self.stages.run(
            "collect" if policy_factory is None else "collect on-policy", folder / DONE_FILE, run
        )

    def train(self, datasets: list[Path], variant: str, round2: bool = False) -> None:
        from regrasp.train.config import train_config
        from regrasp.train.loop import train

        s = self.s
        folder = self.run.model(variant, round2)
        iterations = s.no_pose_iterations if variant == "no_pose" else s.iterations
        cfg = train_config(s.preset, iterations, s.seed)

        def run() -> None:
            train(
                datasets,
                folder,
                variant,
                s.preset,
                cfg,
                s.folds,
                0,
                resume=(folder / "checkpoint.pt").exists(),
                progress=self.progress,
            )

        name = f"{'retrain' if round2 else 'train'} {variant}"
        self.stages.run(name, folder / "metrics.json", run)

    def evaluate(
        self, set_name: str, policy: str, recipe_name: str = "paper", round2: bool = False
    ) -> None:
        from regrasp.evaluate.run import evaluate, write_run_config
        from regrasp.policy.build import build_policy
        from regrasp.policy.config import RECIPES

        s = self.s
        names = s.easy_objects if set_name == "easy" else s.hard_objects
        label = policy if recipe_name == "paper" else f"{policy}_{recipe_name}"
        folder = self.run.evaluation(ROUND2_SET if round2 else set_name, label)
        config = RECIPES[recipe_name]

        def run() -> None:
            learned = policy != "cylinder"
            checkpoint = str(self.run.model(policy, round2)) if learned else None
            pol = build_policy(checkpoint, config, "learned" if learned else "cylinder")
            evaluate(
                _objects(set_name, names),
                set_name,
                pol,
                folder,
                s.eval_trials,
                s.seed,
                config.max_regrasps,
                progress=self.progress,
                sim=self.sim,
            )
            write_run_config(
                folder,
                {
                    "policy": "learned" if learned else policy,
                    "checkpoint": checkpoint,
                    "recipe": recipe_name,
                    "objects": set_name,
                    "trials": s.eval_trials,
                    "seed": s.seed,
                    "round": 2 if round2 else 1,
                    "world": self.sim.open_loop.world,
                },
                config if learned else None,
                policy_name=policy,
            )

        name = f"evaluate {set_name} {label}" + (" (round 2)" if round2 else "")
        self.stages.run(name, folder / "metrics.json", run)

    def on_policy_round(self) -> None:
        """The paper's second round: on-policy data, retraining, the hard objects again."""

        from regrasp.collect.protocol import OnPolicyConfig
        from regrasp.model.checkpoint import checkpoint_path, checkpoint_sha256
        from regrasp.policy.build import on_policy_factory
        from regrasp.policy.config import PolicyConfig

        ckpt = str(checkpoint_path(self.run.model(POLICY)))
        cfg = OnPolicyConfig(
            checkpoint=ckpt,
            checkpoint_sha256=checkpoint_sha256(ckpt),
            policy=PolicyConfig().to_dict(),
        )
        factory = on_policy_factory(cfg)
        self.collect(
            self.run.on_policy_data,
            replace(self.collect_cfg, seed=self.s.seed + 1, on_policy=cfg),
            self.s.on_policy_trials,
            factory,
        )
        for variant in LEARNED:
            self.train([self.run.data, self.run.on_policy_data], variant, round2=True)
        for policy, recipe_name in self.s.evaluations or EVALUATIONS:  # the cylinder again
            self.evaluate("hard", policy, recipe_name, round2=True)

    def min_force(self) -> None:
        from regrasp.evaluate.min_force import min_force_experiment
        from regrasp.evaluate.run import write_run_config
        from regrasp.policy.build import build_policy
        from regrasp.policy.config import PolicyConfig

        def run() -> None:
            set_name, name = MIN_FORCE_OBJECT
            ckpt = str(self.run.model(POLICY))
            policies = {
                o: build_policy(ckpt, PolicyConfig(objective=o))
                for o in ("max_success", "min_force")
            }
            min_force_experiment(
                _objects(set_name, None),
                name,
                policies,
                self.run.min_force,
                self.s.min_force_trials,
                self.s.seed,
                sim=self.sim,
            )
            arguments = {
                "objects": set_name,
                "object": name,
                "trials": self.s.min_force_trials,
                "seed": self.s.seed,
                "checkpoint": ckpt,
                "world": self.sim.open_loop.world,
            }
            write_run_config(self.run.min_force, arguments, PolicyConfig())

        self.stages.run("minimum force", self.run.min_force / "min_force.md", run)

    def analyses_and_video(self) -> None:
        from regrasp.evaluate.analyses import run_analyses
        from regrasp.evaluate.record import record_episode
        from regrasp.policy.build import build_policy

        def analyses() -> None:
            episodes = sorted(self.run.table2.glob(f"*/{POLICY}/episodes.jsonl"))
            run_analyses(
                self.run.analyses, self.run.model(POLICY), self.run.model("no_pose"), episodes
            )

        def video() -> None:
            set_name, name = RECORD_OBJECT
            policy = build_policy(str(self.run.model(POLICY)))
            record_episode(
                _objects(set_name, None),
                name,
                policy,
                self.run.episode_video,
                self.s.seed,
                sim=self.sim,
            )

        self.stages.run("analyses", self.run.analyses / "analyses.json", analyses)
        self.stages.run("record an episode", self.run.episode_video, video)


def run_demo(
    out: str | Path = "runs/demo",
    scale: str | DemoScale = "small",
    progress: bool = True,
    log: Callable[[str], None] = print,
    sim: SimConfig | None = None,
) -> Path:
    """Run (or continue) the demo in ``out`` in the world ``sim`` (default: the default world,
    realistic); returns the report's HTML path."""
    from regrasp.data.summary import render_grid
    from regrasp.pipeline.report import write_report

    if isinstance(scale, str):
        if scale not in SCALES:
            raise ConfigError("scale", f"must be one of {', '.join(SCALES)}, got {scale!r}")
        scale = SCALES[scale]
    demo = _Demo(Path(out), scale, progress, log, sim or SimConfig())
    run = demo.run
    datasets = demo.build()
    demo.stages.run(
        "example images",
        run.dataset_grid,
        lambda: render_grid(datasets[0], run.dataset_grid, 8, scale.seed),
    )
    for variant in VARIANTS:
        if not (scale.recipe and variant == POLICY):  # the recipe trained it
            demo.train(datasets, variant)
    for set_name in ("easy", "hard"):
        for policy, recipe_name in scale.evaluations or EVALUATIONS:
            demo.evaluate(set_name, policy, recipe_name)
    if scale.on_policy_trials:
        demo.on_policy_round()
    demo.min_force()
    demo.analyses_and_video()
    return write_report(run.root)[1]
