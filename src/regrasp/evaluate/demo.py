"""`regrasp demo`: the whole pipeline in one command, into one run folder with a report.

Stages: collect self-supervised trials on the ``train`` objects -> train (and Platt-calibrate)
the tactile+vision, vision-only and no-pose models, validated on held-out objects -> evaluate
tactile+vision vs vision vs the cylinder baseline on ``easy`` and ``hard`` objects (Table 2)
-> [paper scale: an on-policy round, retraining, ``hard`` again] -> the minimum-force
experiment -> the analyses figures -> one recorded episode -> ``report.md``/``report.html``.

A stage whose output is complete is kept (re-running continues an interrupted demo); a run
folder made at another scale is refused. Per-stage wall times go to ``demo.json``.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from regrasp import fileio


@dataclass(frozen=True)
class DemoScale:
    """How big each stage is. ``None`` object lists mean the whole set."""

    name: str
    train_trials: int  # self-supervised trials on the train objects (paper: 6,450)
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

    def collect_workers(self) -> int:
        return self.workers or max(1, os.cpu_count() or 1)


SCALES: dict[str, DemoScale] = {
    # About 15 minutes on 2 CPU cores (README: measured per stage).
    "small": DemoScale(name="small", train_trials=600, preset="cpu", iterations=1000,
                       no_pose_iterations=600, folds=5,
                       easy_objects=("green_tea_cup", "snack_box", "sponge", "tennis_tin"),
                       hard_objects=("hammer", "marker", "plush_toy", "top_heavy_can"),
                       eval_trials=5, min_force_trials=20, on_policy_trials=0),
    # The paper's sizes: 6,450 trials, the ResNet-50 network for 9,000 iterations (a GPU),
    # all 11 + 11 test objects, 100 minimum-force grasps, ~8,500 on-policy trials (25,404
    # examples in the paper) and retraining before the hard objects.
    "paper": DemoScale(name="paper", train_trials=6450, preset="paper", iterations=None,
                       no_pose_iterations=None, folds=5, easy_objects=None, hard_objects=None,
                       eval_trials=10, min_force_trials=100, on_policy_trials=8468),
}  # fmt: skip

LEARNED = ("tactile_vision", "vision")
VARIANTS = (*LEARNED, "no_pose")
MIN_FORCE_OBJECT = ("easy", "green_tea_cup")
RECORD_OBJECT = ("easy", "green_tea_cup")


class Stages:
    """Runs named stages, skips the finished ones, and keeps their wall times in demo.json."""

    def __init__(self, out: Path, scale: DemoScale, log: Callable[[str], None] = print):
        self.out, self.log = out, log
        self.path = out / "demo.json"
        out.mkdir(parents=True, exist_ok=True)
        self.meta: dict[str, Any] = {"scale": asdict(scale), "stages": {}}
        if self.path.exists():
            old = json.loads(self.path.read_text())
            if old.get("scale") != json.loads(json.dumps(asdict(scale))):
                raise FileExistsError(
                    f"{out} holds a demo at scale {old.get('scale', {}).get('name')!r} with "
                    f"other settings; choose another --out for scale {scale.name!r}"
                )
            self.meta["stages"] = old.get("stages", {})
        self._write()

    def _write(self) -> None:
        fileio.write_text(self.path, json.dumps(self.meta, indent=2))

    def run(self, name: str, done: Path, fn: Callable[[], Any]) -> None:
        """Run ``fn`` unless ``done`` exists (then the stage counts as kept)."""
        if done.exists():
            self.log(f"[demo] {name}: kept ({done.relative_to(self.out)} exists)")
            return
        self.log(f"[demo] {name} ...")
        start = time.perf_counter()
        fn()
        seconds = time.perf_counter() - start
        self.meta["stages"][name] = {"seconds": round(seconds, 1)}
        self._write()
        self.log(f"[demo] {name}: {seconds:.0f} s")


def _objects(set_name: str, names: tuple[str, ...] | None):
    from regrasp.sim.objects import load_object_set

    objects = load_object_set(set_name)
    return objects if names is None else objects.subset(names)


def run_demo(out: str | Path = "runs/demo", scale: str | DemoScale = "small",
             progress: bool = True, log: Callable[[str], None] = print) -> Path:  # fmt: skip
    """Run (or continue) the demo in ``out``; returns the report's HTML path."""
    from regrasp.collect.protocol import CollectConfig, OnPolicyConfig
    from regrasp.collect.workers import checkpoint_sha256, collect
    from regrasp.data.summary import render_grid
    from regrasp.evaluate.analyses import run_analyses
    from regrasp.evaluate.min_force import min_force_experiment
    from regrasp.evaluate.record import record_episode
    from regrasp.evaluate.report import write_report
    from regrasp.evaluate.run import evaluate
    from regrasp.policy.build import build_policy
    from regrasp.train.loop import train, train_config

    if isinstance(scale, str):
        if scale not in SCALES:
            raise ValueError(f"--scale must be one of {', '.join(SCALES)}, got {scale!r}")
        scale = SCALES[scale]
    out = Path(out)
    stages = Stages(out, scale, log)
    s = scale
    data = out / "data"
    train_objects = _objects("train", None)

    def collect_stage(folder: Path, cfg: CollectConfig, trials: int) -> Callable[[], None]:
        def run() -> None:
            collect(train_objects, trials, folder, cfg, workers=s.collect_workers(),
                    progress=progress)  # fmt: skip
            fileio.write_text(folder / "COMPLETE", f"{trials} trials\n")

        return run

    cfg = CollectConfig(objects="train", seed=s.seed, shard_trials=20)
    stages.run("collect", data / "COMPLETE", collect_stage(data, cfg, s.train_trials))
    stages.run(
        "example images",
        out / "dataset_grid.png",
        lambda: render_grid(data, out / "dataset_grid.png", 8, s.seed),
    )

    def train_stage(datasets: list[Path], folder: Path, variant: str) -> Callable[[], None]:
        iterations = s.no_pose_iterations if variant == "no_pose" else s.iterations
        tcfg = train_config(s.preset, iterations, s.seed)

        def run() -> None:
            train(datasets, folder, variant, s.preset, tcfg, s.folds, 0,
                  resume=(folder / "checkpoint.pt").exists(), progress=progress)  # fmt: skip

        return run

    for variant in VARIANTS:
        folder = out / "models" / variant
        stages.run(f"train {variant}", folder / "metrics.json", train_stage([data], folder,
                                                                            variant))  # fmt: skip

    def evaluate_stage(set_name: str, names, policy: str, folder: Path,
                       models: Path) -> Callable[[], None]:  # fmt: skip
        def run() -> None:
            checkpoint = None if policy == "cylinder" else str(models / policy)
            pol = build_policy("cylinder" if policy == "cylinder" else "learned", checkpoint,
                               "max_success", "random", 0.9)  # fmt: skip
            evaluate(_objects(set_name, names), set_name, pol, folder, s.eval_trials, s.seed,
                     10, progress=progress)  # fmt: skip

        return run

    sets = {"easy": s.easy_objects, "hard": s.hard_objects}
    for set_name, names in sets.items():
        for policy in (*LEARNED, "cylinder"):
            folder = out / "table2" / set_name / policy
            stages.run(
                f"evaluate {set_name} {policy}",
                folder / "metrics.json",
                evaluate_stage(set_name, names, policy, folder, out / "models"),
            )

    if s.on_policy_trials:  # the paper's second round: on-policy data, retrain, hard again
        policy_ckpt = out / "models" / "tactile_vision" / "checkpoint.pt"
        on_data = out / "data_on_policy"
        on_cfg = replace(
            cfg,
            seed=s.seed + 1,
            on_policy=OnPolicyConfig(
                checkpoint=str(policy_ckpt), checkpoint_sha256=checkpoint_sha256(policy_ckpt)
            ),
        )
        stages.run(
            "collect on-policy",
            on_data / "COMPLETE",
            collect_stage(on_data, on_cfg, s.on_policy_trials),
        )
        for variant in LEARNED:
            folder = out / "models_round2" / variant
            stages.run(
                f"retrain {variant}",
                folder / "metrics.json",
                train_stage([data, on_data], folder, variant),
            )
        for policy in (*LEARNED, "cylinder"):  # the cylinder again: same seeds, same result
            folder = out / "table2" / "hard_round2" / policy
            stages.run(f"evaluate hard {policy} (round 2)", folder / "metrics.json",
                       evaluate_stage("hard", s.hard_objects, policy, folder,
                                      out / "models_round2"))  # fmt: skip

    def min_force_run() -> None:
        set_name, name = MIN_FORCE_OBJECT
        ckpt = str(out / "models" / "tactile_vision")
        policies = {o: build_policy("learned", ckpt, o, "random", 0.9)
                    for o in ("max_success", "min_force")}  # fmt: skip
        min_force_experiment(_objects(set_name, None), name, policies, out / "min_force",
                             s.min_force_trials, s.seed)  # fmt: skip

    stages.run("minimum force", out / "min_force" / "min_force.md", min_force_run)

    def analyses_run() -> None:
        episodes = sorted(out.glob("table2/*/tactile_vision/episodes.jsonl"))
        run_analyses(out / "analyses", out / "models" / "tactile_vision",
                     out / "models" / "no_pose", episodes)  # fmt: skip

    stages.run("analyses", out / "analyses" / "analyses.json", analyses_run)

    def record_run() -> None:
        set_name, name = RECORD_OBJECT
        policy = build_policy("learned", str(out / "models" / "tactile_vision"), "max_success",
                              "random", 0.9)  # fmt: skip
        record_episode(_objects(set_name, None), name, policy, out / "episode.gif", s.seed)

    stages.run("record an episode", out / "episode.gif", record_run)
    _, page = write_report(out)
    return page
