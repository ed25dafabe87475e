"""The oracle's numbers (``oracle.json``), its table (``oracle.md``) and figure (``oracle.png``)
from the per-start measurements of ``regrasp.evaluate.oracle``.

Per object, over its starts: ``cylinder``, ``close_in_place`` and ``best_of_k`` are fractions of
starts (the baseline held; closing in place held; some of the K regrasps held), ``random_action``
the fraction of all replayed regrasps that held, ``headroom`` = best_of_k - close_in_place; with
a model, ``policy_choice`` (its chosen regrasp held), ``regret`` = best_of_k - policy_choice and
``ranking_auc`` (the mean over starts with both outcomes of the ROC-AUC of the model's predicted
probabilities of the K regrasps against their true outcomes). A set's figure is the mean of its
objects', as the paper's set averages.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from regrasp import fileio
from regrasp.train.metrics import roc_auc

FIELDS = ("cylinder", "close_in_place", "random_action", "best_of_k", "headroom")
POLICY_FIELDS = ("policy_choice", "regret", "ranking_auc")
HELD_FROM = 0.8  # an object should be held by some regrasp from this share of its starts


def object_stats(parts: list[dict]) -> dict:
    """The oracle's figures of one object from its starts' measurements."""
    outcomes = np.array([p["outcomes"] for p in parts], dtype=float)  # starts x K
    best = float(np.mean(outcomes.max(axis=1)))
    close = float(np.mean([p["close_in_place"] for p in parts]))
    stats = {
        "starts": len(parts),
        "actions": int(outcomes.shape[1]),
        "cylinder": float(np.mean([p["cylinder"] for p in parts])),
        "close_in_place": close,
        "random_action": float(outcomes.mean()),
        "best_of_k": best,
        "headroom": best - close,
    }
    if all("choice_outcome" in p for p in parts):
        choice = float(np.mean([p["choice_outcome"] for p in parts]))
        aucs = [
            roc_auc(np.array(p["predicted"]), np.array(p["outcomes"], dtype=float)) for p in parts
        ]
        aucs = [a for a in aucs if not np.isnan(a)]
        stats.update(
            policy_choice=choice,
            regret=best - choice,
            ranking_auc=float(np.mean(aucs)) if aucs else None,
            ranked_starts=len(aucs),
        )
    return stats


def set_stats(per_object: dict[str, dict]) -> dict:
    """Means over a set's objects; which objects no regrasp holds from enough starts."""
    rows = list(per_object.values())
    out: dict = {"objects": len(rows)}
    for key in FIELDS + POLICY_FIELDS:
        values = [r[key] for r in rows if r.get(key) is not None]
        if values:
            out[key] = float(np.mean(values))
        elif any(key in r for r in rows):  # e.g. no start had both outcomes to rank
            out[key] = None
    out["rarely_held"] = sorted(n for n, r in per_object.items() if r["best_of_k"] < HELD_FROM)
    return out


def read_parts(out: Path, sets: dict, starts: int) -> dict[str, dict[str, list[dict]]]:
    from regrasp.evaluate.oracle import part_path

    return {
        s: {
            name: [json.loads(part_path(out, s, name, t).read_text()) for t in range(starts)]
            for name in objects.names()
        }
        for s, objects in sets.items()
    }


def write_summary(out: Path, sets: dict, cfg) -> dict:
    """oracle.json (``sets`` and ``objects``), oracle.md and oracle.png; returns the JSON."""
    parts = read_parts(out, sets, cfg.starts)
    objects = {name: object_stats(p) for by_name in parts.values() for name, p in by_name.items()}
    result = {
        "config": cfg.to_dict(),
        "sets": {s: set_stats({n: objects[n] for n in by_name}) for s, by_name in parts.items()},
        "objects": objects,
    }
    _figure(result, parts, out / "oracle.png")
    fileio.write_text(out / "oracle.md", markdown(result, parts))
    fileio.write_text(out / "oracle.json", json.dumps(result, indent=2))  # written last
    return result


def _pct(v) -> str:
    return "-" if v is None else f"{v:.1%}"


def markdown(result: dict, parts: dict) -> str:
    cfg = result["config"]
    keys = list(FIELDS) + [k for k in POLICY_FIELDS if any(k in s for s in result["sets"].values())]
    head = "| " + " | ".join(["objects", *keys]) + " |"
    rule = "|---" * (len(keys) + 1) + "|"
    lines = [
        f"Counterfactual replay: {cfg['starts']} starts per object, {cfg['actions']} "
        f"random regrasps per start (seed {cfg['seed']}; closing in place and the "
        f"cylinder baseline at {cfg['close_force_n']:g} N).",
        "",
        head,
        rule,
    ]
    for s, stats in result["sets"].items():
        cells = [f"{s} ({stats['objects']})"] + [_pct(stats.get(k)) for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    for s, by_name in parts.items():
        rarely = result["sets"][s]["rarely_held"]
        lines += [
            "",
            f"`{s}`, per object"
            + (
                f" (held by no regrasp from {HELD_FROM:.0%} of the starts: {', '.join(rarely)})"
                if rarely
                else ""
            )
            + ":",
            "",
            head.replace("objects", "object", 1),
            rule,
        ]
        for name in by_name:
            o = result["objects"][name]
            lines.append("| " + " | ".join([name] + [_pct(o.get(k)) for k in keys]) + " |")
    return "\n".join(lines) + "\n"


def _figure(result: dict, parts: dict, path: Path) -> None:
    plt = fileio.pyplot()
    shown = ["cylinder", "close_in_place", "random_action", "best_of_k"]
    if any("policy_choice" in s for s in result["sets"].values()):
        shown.append("policy_choice")
    fig, axes = plt.subplots(
        len(parts), 1, figsize=(12, 3.2 * len(parts)), squeeze=False, layout="constrained"
    )
    width = 0.8 / len(shown)
    for ax, (s, by_name) in zip(axes[:, 0], parts.items(), strict=True):
        names = list(by_name)
        x = np.arange(len(names))
        for k, key in enumerate(shown):
            values = [result["objects"][n].get(key) or 0.0 for n in names]
            ax.bar(x + (k - (len(shown) - 1) / 2) * width, values, width, label=key)
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, 1.2)  # room for the legend above the bars
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_ylabel("success")
        ax.set_title(
            f"{s}: headroom {result['sets'][s]['headroom']:+.1%} (best of "
            f"{result['config']['actions']} - close in place)",
            fontsize=10,
        )
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=len(shown), loc="upper left")
    fileio.save_figure(fig, path)
    plt.close(fig)
