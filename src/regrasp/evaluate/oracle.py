"""`regrasp oracle`: counterfactual replay as a measuring instrument.

No real robot can do this: from the exact saved state of an evaluation episode's start (the
object as placed, the open gripper at the learned policy's first pose) the simulator replays K
regrasps and records the true outcome of each (close, lift, hold 4 s). Per start it also runs
the cylinder baseline from the same placement and closes in place at 10 N; with a model, it
scores the K actions and executes the planner's own choice. What that measures:

- ``headroom`` = ``best_of_k`` - ``close_in_place``: how much a regrasp *can* add in this world;
- ``regret`` = ``best_of_k`` - ``policy_choice``: how much the planner leaves on the table;
- ``ranking_auc``: whether the model orders one state's actions as their true outcomes do.

Start t of an object is the evaluation's trial t (``evaluate.run.episode_rng``): the same
placement, the same cylinder episode, the same learned start as ``regrasp evaluate --seed``.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from regrasp import fileio
from regrasp.errors import ConfigError, RegraspError, check_count
from regrasp.evaluate.episode import run_placed
from regrasp.evaluate.run import MAX_TRIALS_PER_OBJECT, episode_rng
from regrasp.parallel import map_unordered
from regrasp.plan.actions import sample_candidates
from regrasp.policy.baselines import CylinderPolicy
from regrasp.sim.config import (
    CYLINDER_FORCE_N,
    MAX_REGRASPS,
    MAX_REGRASPS_LIMIT,
    SimConfig,
    open_loop_config,
    with_world,
)
from regrasp.sim.episode import approach_first_grasp, place_object, regrasp
from regrasp.sim.objects import name_seed
from regrasp.sim.privileged import observe
from regrasp.sim.world import World

MAX_ACTIONS = 10_000  # random regrasps replayed per start (each a lift and a 4 s hold)


@dataclass(frozen=True)
class OracleConfig:
    """What determines an oracle run; saved with it and checked on resume (``starts`` may
    grow: more starts add to the finished ones)."""

    starts: int = 5  # evaluation placements per object
    actions: int = 40  # random regrasps replayed from each start
    seed: int = 0
    close_force_n: float = CYLINDER_FORCE_N  # close in place, and the cylinder baseline's force
    max_regrasps: int = MAX_REGRASPS  # of the cylinder baseline's episode (it lifts at once)
    checkpoint: str | None = None  # a model whose planner choice and ranking are measured
    checkpoint_sha256: str = ""
    # The learned policy making that choice: a PolicyConfig.to_dict() (empty: no model).
    policy: dict = field(default_factory=dict)
    world: str = "realistic"  # the robot's open-loop errors (sim.config.WORLDS)
    calibration_seed: int | None = None  # one calibration for the run (None: per placement)

    def __post_init__(self) -> None:
        check_count("starts", self.starts, 1, MAX_TRIALS_PER_OBJECT)
        check_count("actions", self.actions, 1, MAX_ACTIONS)
        check_count("max_regrasps", self.max_regrasps, 0, MAX_REGRASPS_LIMIT)
        open_loop_config(self.world, self.calibration_seed)  # a ConfigError when bad

    def to_dict(self) -> dict:
        return asdict(self)


def _lifted(world: World, state: dict, motion, force_n: float) -> bool:
    """The true outcome of one regrasp from ``state``: close, lift, hold."""
    world.reset_to(state)
    return bool(regrasp(world, motion, force_n, lift=True).success)


def _generator_at(state: dict) -> np.random.Generator:
    rng = np.random.default_rng()
    rng.bit_generator.state = copy.deepcopy(state)
    return rng


def measure_start(world: World, name: str, start: int, cfg: OracleConfig, policy=None) -> dict:
    """Everything the oracle records for start ``start`` of object ``name``: the cylinder
    baseline's outcome, closing in place, the true outcome of K random regrasps (and, with a
    learned ``policy``, its predicted probabilities for them, its choice and that choice's
    outcome)."""
    rng = episode_rng(cfg.seed, name, start)
    place_object(world, name, rng)
    placed, after_placement = world.get_state(), rng.bit_generator.state
    baseline = CylinderPolicy(force_n=cfg.close_force_n, sim=world.config)
    cylinder = run_placed(world, baseline, _generator_at(after_placement), cfg.max_regrasps)
    world.reset_to(placed)
    rng = _generator_at(after_placement)  # the learned policy's start, as evaluated
    approach_first_grasp(world, rng)
    s0 = world.get_state()
    ranges = world.config.action_ranges()
    actions = sample_candidates(
        np.random.default_rng([cfg.seed, name_seed(name), start, 1]), cfg.actions, 0, ranges
    )
    out = {
        "object": name,
        "start": start,
        "cylinder": bool(cylinder.success),
        "close_in_place": _lifted(world, s0, np.zeros(4), cfg.close_force_n),
        "actions": actions.tolist(),
        "outcomes": [_lifted(world, s0, a[:4], a[4]) for a in actions],
    }
    if policy is not None:
        world.reset_to(s0)
        obs0 = observe(world, getattr(policy, "reads_world_state", False))
        policy.reset()  # each start is a decision of its own
        out["predicted"] = policy.score_fn(obs0)(actions).astype(float).tolist()
        choice = policy.act(obs0, rng)
        out["choice"] = [*map(float, choice.motion), float(choice.force_n)]
        out["choice_predicted"] = float(choice.predicted_success)
        out["choice_outcome"] = _lifted(world, s0, choice.motion, choice.force_n)
    return out


def smallest_held(part: dict) -> list[float] | None:
    """Of a start's replayed regrasps (a part of ``measure_start``), the smallest that held
    (motion in mm and rotation in degrees alike; dx, dy, dz [m], dyaw [rad], force [N]);
    None when none held."""
    held = [a for a, ok in zip(part["actions"], part["outcomes"], strict=True) if ok]
    if not held:
        return None
    return min(held, key=lambda a: math.hypot(1000 * math.hypot(*a[:3]), math.degrees(a[3])))


def replay_start(world: World, name: str, start: int, cfg: OracleConfig, action) -> dict:
    """Start ``start`` of ``name`` replayed as the oracle ran it: closing in place at its
    force, lift and hold; then, from the same first pose, ``action`` (dx, dy, dz, dyaw,
    force) with its lift. Both outcomes; with a frame hook on ``world``, a film of both."""
    rng = episode_rng(cfg.seed, name, start)
    place_object(world, name, rng)
    approach_first_grasp(world, rng)
    s0 = world.get_state()
    in_place = _lifted(world, s0, np.zeros(4), cfg.close_force_n)
    return {
        "close_in_place": in_place,
        "action": list(action),
        "held": _lifted(world, s0, action[:4], action[4]),
    }


# ------------------------------------------------------------------ running it, resumably
CONFIG_FILE = "oracle_config.json"
PARTS = "parts"  # one JSON file per (set, object, start), written atomically


def set_key(set_name: str) -> str:
    """A file-name-safe key of an object set (a built-in name or a YAML path)."""
    stem = Path(set_name).stem if set_name.endswith((".yaml", ".yml")) else set_name
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in stem)


def part_path(out: Path, set_name: str, name: str, start: int) -> Path:
    return out / PARTS / f"{set_key(set_name)}__{name}__{start:04d}.json"


class _Measurer:
    """One World per object set and the optional policy, in one process."""

    def __init__(self, sets: dict, cfg: OracleConfig, policy_factory=None):
        import regrasp  # noqa: F401  (MUJOCO_GL first, in a fresh worker process)

        self.sets, self.cfg = sets, cfg
        self.worlds: dict[str, World] = {}
        self.policy = policy_factory() if policy_factory is not None else None

    def __call__(self, job: tuple[str, str, int]) -> tuple[tuple[str, str, int], dict]:
        set_name, name, start = job
        if set_name not in self.worlds:
            self.worlds[set_name] = World(self.sets[set_name], oracle_sim(self.cfg))
        return job, measure_start(self.worlds[set_name], name, start, self.cfg, self.policy)


def oracle_sim(cfg: OracleConfig) -> SimConfig:
    """The world an oracle run replays in: its model's (the default world without one), with
    the run's open-loop errors."""
    sim = None
    if cfg.checkpoint is not None:
        from regrasp.model.checkpoint import load_checkpoint, sim_config_of

        sim = sim_config_of(load_checkpoint(cfg.checkpoint))
    return with_world(sim, cfg.world, cfg.calibration_seed)


def read_oracle_start(out: Path, set_name: str, name: str, start: int) -> tuple[OracleConfig, dict]:
    """(the config of the oracle run in ``out``, what it recorded for start ``start`` of
    ``name`` in ``set_name``); RegraspError naming the file when either is missing."""
    out = Path(out)
    path = out / CONFIG_FILE
    try:
        meta = json.loads(path.read_text())
    except FileNotFoundError:
        raise RegraspError(f"{out}: not an oracle run (no {CONFIG_FILE})") from None
    except json.JSONDecodeError as exc:
        raise RegraspError(f"{path}: not valid JSON ({exc})") from exc
    saved = {**_BEFORE_SETTINGS, **meta.get("config", {})}
    cfg = OracleConfig(**{**saved, "starts": start + 1})
    part = part_path(out, set_name, name, start)
    if not part.is_file():
        raise RegraspError(f"{out}: no start {start} of {name} in {set_name} ({part.name})")
    return cfg, json.loads(part.read_text())


# A run made before a setting existed ran with its default (the world: ideal, the only one
# there was).
_BEFORE_SETTINGS = {k: v for k, v in asdict(OracleConfig(world="ideal")).items() if k != "starts"}


def _prepare(out: Path, sets: dict, cfg: OracleConfig) -> None:
    """Create or check the run folder: another configuration (other than more starts) or
    other objects is refused rather than mixed."""
    meta = {
        "config": {k: v for k, v in cfg.to_dict().items() if k != "starts"},
        "objects": {s: o.content_sha256 for s, o in sets.items()},
    }
    path = out / CONFIG_FILE
    (out / PARTS).mkdir(parents=True, exist_ok=True)
    if path.exists():
        old = json.loads(path.read_text())
        old["config"] = {**_BEFORE_SETTINGS, **old.get("config", {})}
        if old != json.loads(json.dumps(meta)):
            raise RegraspError(
                f"{out} holds an oracle run with other settings or objects; "
                "use the same ones (more starts may be added) or a new "
                "folder"
            )
    else:
        fileio.write_text(path, json.dumps(meta, indent=2))


def run_oracle(
    sets: dict,
    cfg: OracleConfig,
    out: Path,
    workers: int = 1,
    policy_factory=None,
    progress: bool = True,
) -> dict:
    """Measure every start of every object of ``sets`` (set name -> ObjectSet) into ``out``
    (resuming: finished starts are kept), then write oracle.json, oracle.md and oracle.png."""
    from tqdm import tqdm

    from regrasp.evaluate.oracle_summary import write_summary

    if workers < 1:
        raise ConfigError("workers", f"must be at least 1, got {workers}")
    out = Path(out)
    _prepare(out, sets, cfg)
    jobs = [
        (s, name, t)
        for s, objects in sets.items()
        for name in objects.names()
        for t in range(cfg.starts)
        if not part_path(out, s, name, t).is_file()
    ]
    with tqdm(total=len(jobs), disable=not progress, desc="oracle", unit="start") as bar:
        results = map_unordered(_Measurer, (sets, cfg, policy_factory), jobs, workers)
        for (s, name, t), result in results:
            fileio.write_text(part_path(out, s, name, t), json.dumps(result))
            bar.update(1)
    return write_summary(out, sets, cfg)
