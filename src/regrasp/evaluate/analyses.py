"""What the learned model does (paper, "Understanding the Learned Visuo-Tactile Model").

Four PNG figures, each with the numbers behind it in ``analyses.json``:

- ``force_sweep.png``: predicted success against the grasp force (zero motion) for a
  stable and an unstable held-out contact state, and the median over all of them;
- ``height_sweep.png``: predicted success against a vertical motion of -2 to +2 cm;
- ``action_histograms.png``: the regrasps the tactile+vision policy executed in its
  successful evaluation grasps (the paper: almost 50% of z-motions at the maximum -2 cm);
- ``move_down.png``: the held-out examples for which the ``no_pose`` model (which cannot see
  the height above the table) predicts the most and the least gain from moving down 2 cm,
  with their GelSight difference images.

"Held-out" is the validation split of the model's own training run (its ``config.json``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp import fileio
from regrasp.errors import RegraspError
from regrasp.plan.actions import ActionRanges, action_vectors, paper_ranges


def held_out_states(model_dir: str | Path, max_states: int = 200, seed: int = 0):
    """(model, scorer, states): the model and up to ``max_states`` held-out ``grasp`` examples
    (the state before the regrasp) where both GelSights show contact, each a dataset item.
    Held out: the validation split saved with the model (``splits.json``)."""
    from regrasp.collect.labels import tactile_contact
    from regrasp.data.dataset import GraspDataset
    from regrasp.data.splits import load_split
    from regrasp.model.checkpoint import load_checkpoint, single_model
    from regrasp.plan.scoring import FastScorer

    model_dir = Path(model_dir)
    config = _training_config(model_dir)
    model = single_model(load_checkpoint(model_dir), "the analyses")
    data = [Path(d) for d in config["data"]]
    if not all(d.is_dir() for d in data):
        raise RegraspError(
            f"{', '.join(map(str, data))}: the dataset {model_dir} was "
            "trained on is not here (paths are relative to where it was "
            "trained)"
        )
    grasps = GraspDataset(data, kinds=("grasp",), label=config["train"]["label"])
    val = load_split(model_dir, "val", grasps)
    states = []
    for r in np.random.default_rng(seed).permutation(len(val)):
        item = val[int(r)]
        if all(tactile_contact(*(v.numpy() for v in F.state_images(item, s))) for s in F.SIDES):
            states.append(item)
            if len(states) == max_states:
                break
    if not states:
        raise RegraspError(f"{model_dir}: no held-out example with contact on both GelSights")
    return model, FastScorer(model), states


def _training_config(model_dir: Path) -> dict:
    path = Path(model_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no training config (a `regrasp train` folder?)")
    return json.loads(path.read_text())


def model_ranges(model_dir: Path) -> ActionRanges:
    """The action ranges of the world a model's data came from."""
    from regrasp.model.checkpoint import load_checkpoint, sim_config_of

    sim = sim_config_of(load_checkpoint(model_dir))
    return paper_ranges() if sim is None else sim.action_ranges()


def _sweep(scorer, item: dict, candidates: np.ndarray) -> np.ndarray:
    state = scorer.encode(item)
    pose = item[F.POSE].numpy().astype(float)
    vec = action_vectors(candidates, pose, float(item[F.FORCE_BEFORE]))
    return scorer.probabilities(state, vec)


def force_candidates(forces_n: np.ndarray) -> np.ndarray:
    c = np.zeros((len(forces_n), 5))
    c[:, 4] = forces_n
    return c


def height_candidates(dz_m: np.ndarray, force_n: float) -> np.ndarray:
    c = np.zeros((len(dz_m), 5))
    c[:, 2] = dz_m
    c[:, 4] = force_n
    return c


def _state_images(ax_row, item: dict, title: str) -> None:
    from regrasp.sim.montage import state_tiles

    for ax, (img, label) in zip(ax_row, state_tiles(item), strict=True):
        ax.imshow(img)
        ax.set_title(label, fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    ax_row[0].set_ylabel(title, fontsize=8)


def force_sweep(
    scorer, states: list[dict], out_png: Path, ranges: ActionRanges | None = None
) -> dict:
    """``scorer`` and ``states`` as ``held_out_states`` gives them."""
    plt = fileio.pyplot()
    ranges = ranges or paper_ranges()
    forces = np.linspace(*ranges.force_range_n, 43)
    curves = np.stack([_sweep(scorer, s, force_candidates(forces)) for s in states])
    stable = int(np.argmax(curves.mean(1)))
    drop = curves.max(1) - curves[:, -1]  # how much the strongest grasp loses to the best
    unstable = int(np.argmax(drop)) if drop.max() > 0.02 else int(np.argmin(curves.mean(1)))
    fig = plt.figure(figsize=(11, 5.6), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=[2.2, 1])
    picks = [
        (stable, "stable contact (highest mean)"),
        (unstable, "unstable contact (largest loss at 25 N)"),
    ]
    for col, (i, label) in enumerate(picks):
        ax = fig.add_subplot(grid[0, col])
        outcome = "held" if float(states[i][F.LABEL]) > 0.5 else "dropped"
        ax.plot(forces, curves[i], lw=2)
        ax.set_title(
            f"{label}\n{states[i][F.OBJECT_NAME]}, after its regrasp: {outcome}", fontsize=9
        )
        ax.set_xlabel("grasp force (N), no motion")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        if col == 0:
            ax.set_ylabel("predicted success")
        cells = grid[1, col].subgridspec(1, 3)
        _state_images([fig.add_subplot(cells[0, k]) for k in range(3)], states[i], "")
    ax = fig.add_subplot(grid[0, 2])
    q25, q50, q75 = np.percentile(curves, [25, 50, 75], axis=0)
    ax.fill_between(forces, q25, q75, alpha=0.3, label="interquartile range")
    ax.plot(forces, q50, lw=2, label="median")
    ax.set_title(f"all {len(states)} held-out contact states", fontsize=9)
    ax.set_xlabel("grasp force (N), no motion")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    rising = float(np.mean(curves[:, -1] > curves[:, 0]))
    fig.suptitle(
        f"Predicted success vs force ({rising:.0%} of states predict more success "
        "at 25 N than at 4 N)",
        fontsize=10,
    )
    _save(fig, out_png)
    return {
        "states": len(states),
        "forces_n": forces.tolist(),
        "stable": {"object": states[stable][F.OBJECT_NAME], "p": curves[stable].tolist()},
        "unstable": {"object": states[unstable][F.OBJECT_NAME], "p": curves[unstable].tolist()},
        "median_p": q50.tolist(),
        "fraction_rising": rising,
    }


def height_sweep(
    scorer, states: list[dict], out_png: Path, ranges: ActionRanges | None = None
) -> dict:
    """``scorer`` and ``states`` as ``held_out_states`` gives them."""
    plt = fileio.pyplot()
    ranges = ranges or paper_ranges()
    m = ranges.max_translation_m
    dz = np.linspace(-m, m, 41)
    curves = np.stack(
        [_sweep(scorer, s, height_candidates(dz, float(s[F.FORCE_BEFORE]))) for s in states]
    )
    fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
    for c in curves[:: max(1, len(curves) // 8)][:8]:
        ax.plot(dz * 100, c, lw=0.8, alpha=0.5, color="grey")
    q25, q50, q75 = np.percentile(curves, [25, 50, 75], axis=0)
    ax.fill_between(dz * 100, q25, q75, alpha=0.3, label="interquartile range")
    ax.plot(dz * 100, q50, lw=2, label=f"median of {len(states)} held-out states")
    down = float(np.mean(curves[:, 0] > curves[:, -1]))
    ax.set_title(
        f"Predicted success vs height change (force unchanged, no other motion);\n"
        f"{down:.0%} of states prefer -2 cm to +2 cm",
        fontsize=9,
    )
    ax.set_xlabel("vertical motion dz (cm)")
    ax.set_ylabel("predicted success")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, out_png)
    return {
        "states": len(states),
        "dz_m": dz.tolist(),
        "median_p": q50.tolist(),
        "fraction_prefer_down": down,
    }


def read_episodes(paths: list[Path]) -> list[dict]:
    episodes = []
    for path in paths:
        if not Path(path).is_file():
            raise FileNotFoundError(f"{path}: no episodes (written by `regrasp evaluate`)")
        episodes += [json.loads(line) for line in Path(path).read_text().splitlines() if line]
    return episodes


def action_histograms(
    episode_files: list[Path], out_png: Path, policy: str, ranges: ActionRanges | None = None
) -> dict:
    """Histograms of every regrasp executed in the successful episodes."""
    plt = fileio.pyplot()
    ranges = ranges or paper_ranges()
    episodes = read_episodes(episode_files)
    actions = [a for e in episodes if e["success"] for a in e["actions"]]
    m_cm = ranges.max_translation_m * 100
    # (episode key, axis label, scale to the shown unit, shown range, summary key)
    panels = [
        ("dx_m", "x motion (cm)", 100, (-m_cm, m_cm), "mean_dx_cm"),
        ("dy_m", "y motion (cm)", 100, (-m_cm, m_cm), "mean_dy_cm"),
        ("dz_m", "z motion (cm)", 100, (-m_cm, m_cm), "mean_dz_cm"),
        (
            "dyaw_rad",
            "rotation (deg)",
            180 / math.pi,
            (-ranges.max_rotation_deg, ranges.max_rotation_deg),
            "mean_dyaw_deg",
        ),
        ("force_n", "force (N)", 1, ranges.force_range_n, "mean_force_n"),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(13, 2.8), layout="constrained")
    summary: dict[str, Any] = {
        "policy": policy,
        "episodes": len(episodes),
        "successful": sum(e["success"] for e in episodes),
        "actions": len(actions),
    }
    for ax, (key, label, scale, lim, name) in zip(axes, panels, strict=True):
        values = np.array([a[key] for a in actions], dtype=float) * scale
        if len(values):
            ax.hist(
                values, bins=np.linspace(*lim, 15), weights=np.full(len(values), 1 / len(values))
            )
            summary[name] = float(values.mean())
        ax.set_xlabel(label)
        ax.set_xlim(*lim)
    axes[0].set_ylabel("fraction of regrasps")
    dz = np.array([a["dz_m"] for a in actions])
    at_max_down = float(np.mean(dz <= -0.95 * ranges.max_translation_m)) if len(dz) else 0.0
    summary["fraction_dz_at_max_down"] = at_max_down
    fig.suptitle(
        f"Regrasps of {policy} in its {summary['successful']} successful grasps "
        f"({len(actions)} regrasps; {at_max_down:.0%} of z-motions at the maximum "
        "-2 cm)",
        fontsize=10,
    )
    _save(fig, out_png)
    return summary


def move_down(model_dir, out_png: Path, k: int = 3, ranges: ActionRanges | None = None) -> dict:
    """Held-out states with the most and least predicted gain of moving down the full range
    against not moving (force unchanged), for a model without the pose input."""
    plt = fileio.pyplot()
    from regrasp.model.checkpoint import load_checkpoint

    if load_checkpoint(model_dir)["model_config"]["use_pose"]:
        raise RegraspError(
            f"{model_dir}: the move-down analysis needs a no_pose model (one "
            "that cannot read the height above the table)"
        )
    _, scorer, states = held_out_states(model_dir)
    m = (ranges or model_ranges(model_dir)).max_translation_m
    gain = np.array(
        [
            np.diff(
                _sweep(scorer, s, height_candidates(np.array([0.0, -m]), float(s[F.FORCE_BEFORE])))
            )[0]
            for s in states
        ]
    )
    order = np.argsort(gain)
    k = min(k, len(states) // 2) or 1
    picks = [(int(i), "most") for i in order[::-1][:k]] + [(int(i), "least") for i in order[:k]]
    fig, axes = plt.subplots(k, 6, figsize=(13, 2.4 * k + 0.6), layout="constrained", squeeze=False)
    rows = []
    for n, (i, which) in enumerate(picks):
        s = states[i]
        z_cm = float(s[F.POSE][2]) * 100
        column = 0 if which == "most" else 3
        cells = axes[n % k, column : column + 3]
        _state_images(
            cells, s, f"{which} gain: {gain[i]:+.2f}\n{s[F.OBJECT_NAME]}, z {z_cm:.1f} cm"
        )
        rows.append(
            {
                "object": s[F.OBJECT_NAME],
                "gain": float(gain[i]),
                "z_m": z_cm / 100,
                F.TRIAL_ID: int(s[F.TRIAL_ID]),
                "which": which,
            }
        )
    fig.suptitle(
        "Predicted gain in success of moving down 2 cm instead of staying (no_pose "
        "model, held-out examples): the most (left) and the least (right)",
        fontsize=10,
    )
    _save(fig, out_png)
    return {
        "states": len(states),
        "median_gain": float(np.median(gain)),
        "fraction_positive": float(np.mean(gain > 0)),
        "examples": rows,
    }


def _save(fig, path: Path) -> None:
    fileio.save_figure(fig, path)
    fileio.pyplot().close(fig)


def run_analyses(
    out: Path,
    model_dir: Path | None = None,
    no_pose_dir: Path | None = None,
    episode_files: list[Path] | None = None,
    policy: str = "tactile_vision",
) -> dict:
    """The figures whose inputs are given, into ``out``; returns (and writes) their numbers."""
    out = Path(out)
    if model_dir is None and no_pose_dir is None and not episode_files:
        raise RegraspError("nothing to analyse: give a model, a no_pose model or episodes")
    for d in (model_dir, no_pose_dir):  # check every input before anything is written
        if d is not None:
            _training_config(d)
    for f in episode_files or []:
        if not Path(f).is_file():
            raise FileNotFoundError(f"{f}: no episodes (written by `regrasp evaluate`)")
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {}
    ranges = model_ranges(model_dir) if model_dir is not None else None  # read once
    if model_dir is not None:
        _, scorer, states = held_out_states(model_dir)  # once for both sweeps
        results["force_sweep"] = force_sweep(scorer, states, out / "force_sweep.png", ranges)
        results["height_sweep"] = height_sweep(scorer, states, out / "height_sweep.png", ranges)
    if episode_files:
        results["action_histograms"] = action_histograms(
            episode_files, out / "action_histograms.png", policy, ranges
        )
    if no_pose_dir is not None:
        results["move_down"] = move_down(no_pose_dir, out / "move_down.png")
    fileio.write_text(out / "analyses.json", json.dumps(results, indent=2))
    return results
