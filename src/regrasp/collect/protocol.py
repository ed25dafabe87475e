"""One self-supervised grasp trial, as the paper's robot ran them (section "Data Collection").

Trial i is a pure function of (seed, i, object set, config): its random numbers come from
``np.random.default_rng([seed, i])``, so the dataset is the same whatever the worker count.
Each trial yields three examples: ``grasp`` (state, random action, outcome), and the paper's
two augmentations, ``hold`` (the state after the regrasp, zero action) and ``release`` (the
state when the first grasp was released, the same action). Placement, the first pose and the
regrasp are ``regrasp.sim.episode``'s, as in the Gymnasium env and the evaluation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp.collect.labels import tactile_contact
from regrasp.errors import ConfigError, check_count
from regrasp.sim.config import MAX_REGRASPS, SimConfig
from regrasp.sim.cylinder import Cylinder
from regrasp.sim.episode import (
    approach_first_grasp,
    gripper_frame_motion,
    place_object,
    regrasp,
)
from regrasp.sim.objects import drawn_colour
from regrasp.sim.privileged import privileged_state
from regrasp.sim.world import World

OBJECT_COLOURS = ("own", "random")
SHARD_TRIALS = 20  # trials per shard file by default (collect --shard-trials)
MAX_SHARD_TRIALS = 10_000  # a shard is built in memory: at 3 x 162 KiB a trial, 4.6 GiB
# Trial i's drawn colour comes from default_rng([seed, i, OBJECT_COLOUR_STREAM]), a stream
# of its own (branch k's is [seed, i, k], k < 257): the trial's other numbers are unchanged.
OBJECT_COLOUR_STREAM = 0x636F6C


@dataclass(frozen=True)
class TrialConfig:
    """What the trial protocol adds to the world's config (``SimConfig.regrasp`` holds the
    paper's ranges and the first grasp's pose)."""

    fallen_tilt_deg: float = 60.0  # after the trial, report objects tipped over this far
    # The paper replaced its gels several times: trial i wears gel i % gels (gel 0 is the
    # calibrated one, the others replaced gels: regrasp.sim.gelsight_noise).
    gels: int = 1
    # "own": every object in its own colour (ObjectSpec.color); "random": trial i paints its
    # object a colour of its own (OBJECT_COLOUR_STREAM), the same placements, grasps and
    # outcomes as "own" (a colour is nothing physical), so colour cannot name an object.
    object_colour: str = "own"

    def __post_init__(self) -> None:
        if isinstance(self.gels, bool) or not isinstance(self.gels, int) or self.gels < 1:
            raise ConfigError("gels", f"must be an integer of at least 1, got {self.gels!r}")
        if self.object_colour not in OBJECT_COLOURS:
            raise ConfigError(
                "object_colour", f"must be one of {OBJECT_COLOURS}, got {self.object_colour!r}"
            )


@dataclass(frozen=True)
class OnPolicyConfig:
    """Regrasps chosen by a learned model (the paper's second round of data): with
    probability ``exploration`` a trial's regrasp is the random one, otherwise the learned
    policy's choice, the policy as ``policy`` says (a ``PolicyConfig.to_dict()``; empty: the
    paper's recipe)."""

    checkpoint: str = ""
    checkpoint_sha256: str = ""  # a retrained model at the same path is another dataset
    exploration: float = 0.2
    policy: dict = field(default_factory=dict)
    # With branches (collect.onpolicy): the most regrasps of its own the policy makes before
    # its state is branched (uniform in 0..max_depth after the first close).
    max_depth: int = MAX_REGRASPS

    def __post_init__(self) -> None:
        if not 0.0 <= self.exploration <= 1.0:
            raise ConfigError("exploration", f"must be within [0, 1], got {self.exploration}")
        d = self.max_depth
        if isinstance(d, bool) or not isinstance(d, int) or not 0 <= d <= MAX_REGRASPS:
            raise ConfigError(
                "max_depth", f"must be a whole number in [0, {MAX_REGRASPS}], got {d!r}"
            )


@dataclass(frozen=True)
class CollectConfig:
    """Everything that determines a dataset; saved with it and checked on resume."""

    objects: str = "train"
    seed: int = 0
    trial: TrialConfig = field(default_factory=TrialConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    shard_trials: int = SHARD_TRIALS
    on_policy: OnPolicyConfig | None = None  # None: the paper's random regrasps
    # Counterfactual branches: K random regrasps run from each trial's saved first grasp
    # (run_branched_trial); 1: the paper's protocol, its data byte for byte.
    branches: int = 1
    # Of the K branches, the last S regrasp in place (zero motion) at forces stratified over
    # the paper's force range (branch K - S + j: uniform in the j-th of S equal intervals), as
    # the planner's zero-motion force candidates: each state's force threshold is in the data.
    force_sweep: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("seed", f"must be a whole number of at least 0, got {self.seed!r}")
        check_count("shard_trials", self.shard_trials, 1, MAX_SHARD_TRIALS)
        b = self.branches
        if isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 256:
            raise ConfigError("branches", f"must be a whole number in [1, 256], got {b!r}")
        f = self.force_sweep
        if isinstance(f, bool) or not isinstance(f, int) or not 0 <= f < b:
            raise ConfigError(
                "force_sweep", f"must be a whole number in [0, branches - 1 = {b - 1}], got {f!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if self.on_policy is None:  # random-regrasp datasets read as before on-policy existed
            del d["on_policy"]
        if self.force_sweep == 0:  # datasets without force sweeps read as before they existed
            del d["force_sweep"]
        if self.trial.object_colour == "own":  # as before colours were drawn per trial
            del d["trial"]["object_colour"]
        if self.branches == 1:  # the paper's protocol: its metadata as before branches existed
            del d["branches"]
            if self.on_policy is not None:  # the paper's on-policy round has no depth
                del d["on_policy"]["max_depth"]
        return d


@dataclass
class TrialResult:
    """The examples of one trial (dicts of the dataset's fields) and what happened."""

    trial_id: int
    object_name: str
    examples: list[dict[str, Any]]
    success: bool
    fallen: bool
    cylinder: Cylinder | None


def sample_action(
    rng: np.random.Generator, cfg: SimConfig, commanded_pose: np.ndarray
) -> tuple[np.ndarray, float]:
    """Random regrasp (dx, dy, dz [m], dyaw [rad]) and new force [N] uniform in the paper's
    ranges; the motion starts from the commanded pose and is cut where it would leave the
    workspace (the table for z)."""
    r = cfg.action_ranges()
    m = r.max_translation_m
    turn = math.radians(rng.uniform(-r.max_rotation_deg, r.max_rotation_deg))
    motion = np.array([rng.uniform(-m, m), rng.uniform(-m, m), rng.uniform(-m, m), turn])
    motion = cfg.workspace.clip_motion(commanded_pose, motion)
    force = rng.uniform(*r.force_range_n)
    return motion, force


def swept_force(rng: np.random.Generator, cfg: SimConfig, j: int, sweep: int) -> float:
    """Force [N] of the ``j``-th of ``sweep`` in-place regrasps: uniform in the ``j``-th of
    ``sweep`` equal intervals of the paper's force range (stratified: the sweep covers it)."""
    low, high = cfg.action_ranges().force_range_n
    width = (high - low) / sweep
    return low + width * (j + rng.uniform())


def _state(obs: dict, force_before: float, world: World | None = None) -> dict[str, Any]:
    """A stored state from its observation; with ``world`` (in the state ``obs`` was taken
    in) its privileged fields too, which branched shards store (schema 5)."""
    state = {name: obs[name] for name in F.IMAGE_FIELDS}
    state[F.POSE] = obs[F.POSE].astype(np.float32)
    state[F.FORCE_BEFORE] = np.float32(force_before)
    if world is not None:
        state.update(privileged_state(world))
    return state


def _example(state: dict, kind: str, motion: np.ndarray, force_after: float, **meta) -> dict:
    after = np.float32(force_after)  # the change is computed in the stored precision
    return {
        **state,
        F.ACTION: np.array([*motion, after - state[F.FORCE_BEFORE]], dtype=np.float32),
        F.ACTION_GRIPPER_FRAME: gripper_frame_motion(motion[:3], float(state[F.POSE][3])),
        F.FORCE_AFTER: after,
        F.KIND: kind,
        **meta,
    }


def place_trial_object(world: World, trial_id: int, cfg: CollectConfig):
    """Steps 1-2: trial ``trial_id``'s random stream, its object (returned by name), its gel,
    the object's placement and, with ``object_colour="random"``, the object's colour."""
    rng = np.random.default_rng([cfg.seed, trial_id])
    names = world.objects.names()
    name = names[int(rng.integers(len(names)))]
    world.set_gel(trial_id % cfg.trial.gels)
    place_object(world, name, rng)
    if cfg.trial.object_colour == "random":
        colour_rng = np.random.default_rng([cfg.seed, trial_id, OBJECT_COLOUR_STREAM])
        world.set_object_colour(drawn_colour(colour_rng.random(3)))
    return rng, name


def _first_grasp(world: World, trial_id: int, cfg: CollectConfig, depth: bool = False):
    """Steps 1-5: the object, its placement, the first grasp closed and observed. Returns
    (the trial's random stream, object name, fitted cylinder, first force, the grasp's state,
    the observation)."""
    rng, name = place_trial_object(world, trial_id, cfg)
    cyl = approach_first_grasp(world, rng)
    force0 = rng.uniform(*world.config.action_ranges().force_range_n)
    world.close(force0)  # records the pre-contact backgrounds first
    obs = world.observe(depth=depth)  # the dataset stores no depth image
    return rng, name, cyl, force0, _state(obs, force0, world), obs


def run_trial(world: World, trial_id: int, cfg: CollectConfig, policy=None) -> TrialResult:
    """Steps 1-8 of the protocol (docs/dataset.md) for trial ``trial_id``. With ``policy``
    (a learned policy, for ``cfg.on_policy``) the regrasp is the policy's choice, except with
    probability ``cfg.on_policy.exploration``."""
    rng, name, cyl, force0, s_grasp, obs = _first_grasp(world, trial_id, cfg, policy is not None)
    motion, force1 = sample_action(rng, world.config, world.commanded_pose())
    if policy is not None and rng.random() >= cfg.on_policy.exploration:
        policy.reset()  # each trial's regrasp is one decision from the trial's first grasp
        chosen = policy.act(obs, rng)
        motion, force1 = chosen.motion, chosen.force_n
    return _regrasp_trial(world, trial_id, cfg, name, cyl, s_grasp, force0, motion, force1)


def _regrasp_trial(
    world: World,
    trial_id: int,
    cfg: CollectConfig,
    name: str,
    cyl,
    s_grasp: dict,
    force0: float,
    motion,
    force1: float,
    release: dict | None = None,
) -> TrialResult:
    """Steps 6-8 from the closed first grasp: the regrasp, its outcome, the three examples.
    ``release``: the state on release when it is already known (a branch of a saved state
    opens to the state every branch opens to), else observed."""
    seen: dict[str, dict] = {}  # the states on release and after the new close
    observe_release = (
        (lambda: seen.update(release=_state(world.observe(False), force0, world)))
        if release is None
        else None
    )
    done = regrasp(
        world,
        motion,
        force1,
        lift=True,
        on_release=observe_release,
        on_grasp=lambda: seen.update(hold=world.observe(False), held=privileged_state(world)),
    )
    seen.setdefault("release", release)
    motion, force1, success = done.motion, done.force_n, bool(done.success)
    s_hold = {**_state(seen["hold"], force1), **seen["held"]}
    label_tactile = all(
        tactile_contact(world.tactile_image(s), world.tactile_background(s)) for s in F.SIDES
    )
    fallen = world.object_tilt_rad() > math.radians(cfg.trial.fallen_tilt_deg)
    meta = {
        F.LABEL_SIM: success,
        F.LABEL_TACTILE: bool(label_tactile),
        F.OBJECT_NAME: name,
        F.TRIAL_ID: int(trial_id),
        F.SEED: int(cfg.seed),
        F.GEL: world.gel,
    }
    examples = [
        _example(s_grasp, "grasp", motion, force1, **meta),
        _example(s_hold, "hold", np.zeros(4), force1, **meta),
        _example(seen["release"], "release", motion, force1, **meta),
    ]
    return TrialResult(trial_id, name, examples, success, bool(fallen), cyl)


def run_branched_trial(
    world: World, trial_id: int, cfg: CollectConfig, branches: int
) -> list[TrialResult]:
    """Trial ``trial_id``'s first grasp, then ``branches`` random regrasps of it, each run from
    the exact saved state to its outcome (``World.get_state``/``reset_to``: a branch is the
    straight run). Branch 0 is ``run_trial``'s own regrasp, example for example; branch k > 0
    draws its regrasp from ``default_rng([seed, trial_id, k])``. Every branch's ``release``
    example is the state the fingers open to, the same for all (observed once)."""
    if isinstance(branches, bool) or not isinstance(branches, int) or branches < 1:
        raise ConfigError("branches", f"must be a whole number of at least 1, got {branches!r}")
    rng, name, cyl, force0, s_grasp, _ = _first_grasp(world, trial_id, cfg)
    return run_branches(world, trial_id, cfg, branches, (rng, name, cyl, force0, s_grasp))


def run_branches(
    world: World, trial_id: int, cfg: CollectConfig, branches: int, state: tuple, first=None
) -> list[TrialResult]:
    """``branches`` regrasps of the closed grasp the world holds now, each from its exact
    saved state to its outcome. ``state``: (the trial's random stream, object name, fitted
    cylinder, grasp force, the grasp's state); branch 0 draws from that stream, branch k > 0
    from ``default_rng([seed, trial_id, k])``. ``first(rng, motion, force)`` may replace
    branch 0's random regrasp (an on-policy round's own choice). The last ``cfg.force_sweep``
    branches regrasp in place at swept forces (``swept_force``)."""
    rng, name, cyl, force0, s_grasp = state
    sweep_from = branches - cfg.force_sweep
    if sweep_from < 1:
        raise ConfigError("force_sweep", f"{cfg.force_sweep} needs more than {branches} branches")
    saved = world.get_state()
    results, release = [], None
    for k in range(branches):
        if k > 0:
            world.reset_to(saved)
            rng = np.random.default_rng([cfg.seed, trial_id, k])
        motion, force1 = sample_action(rng, world.config, world.commanded_pose())
        if k == 0 and first is not None:
            motion, force1 = first(rng, motion, force1)
        if k >= sweep_from:
            motion = np.zeros(4)
            force1 = swept_force(rng, world.config, k - sweep_from, cfg.force_sweep)
        result = _regrasp_trial(
            world, trial_id, cfg, name, cyl, s_grasp, force0, motion, force1, release
        )
        release = _mark_branch(result, trial_id, k)
        results.append(result)
    return results


def _mark_branch(result: TrialResult, trial_id: int, k: int) -> dict:
    """Mark ``result``'s examples as branch ``k`` of trial ``trial_id``'s state (its grasp and
    release examples share that state's images, stored once); returns the release state,
    which every later branch of the state opens to."""
    for example in result.examples:
        example[F.BRANCH] = k
    result.examples[0][F.STATE_KEY] = (trial_id, "grasp")
    result.examples[2][F.STATE_KEY] = (trial_id, "release")
    release = result.examples[2]
    kept = (*F.IMAGE_FIELDS, F.POSE, F.FORCE_BEFORE, *F.PRIVILEGED_FIELDS)
    return {key: release[key] for key in kept}
