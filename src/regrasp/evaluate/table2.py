"""The paper's Table 2: per-object success (k/N, %), set averages, Wilson 95% intervals."""

from __future__ import annotations

import csv
import io
import math
from collections import defaultdict

import numpy as np

from regrasp.evaluate.episode import Episode

# Table 2 of Calandra et al. 2018, average grasp success (%), real robot.
PAPER_TABLE2 = {
    "easy": {"vision": 63.2, "tactile_vision": 94.0, "cylinder": 75.9},
    "hard": {"vision": 50.0, "tactile_vision": 73.6, "cylinder": 66.8},
}


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95% by default)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def episode_stats(eps: list[Episode]) -> dict:
    """trials, successes, success_rate, Wilson interval, mean_regrasps, mean_force_n (over
    the successful grasps; NaN when none), and the lifts the policy chose (every episode
    not lifted by the regrasp limit) and those the limit forced, each with how many held."""
    k = sum(e.success for e in eps)
    good = [e.force_n for e in eps if e.success]
    lo, hi = wilson_interval(k, len(eps))
    forced = [e for e in eps if e.forced_lift]
    return {
        "trials": len(eps),
        "successes": k,
        "success_rate": k / len(eps),
        "wilson_low": lo,
        "wilson_high": hi,
        "mean_regrasps": float(np.mean([e.regrasps for e in eps])),
        "mean_force_n": float(np.mean(good)) if good else float("nan"),
        "lifts_chosen": len(eps) - len(forced),
        "lifts_chosen_held": k - sum(e.success for e in forced),
        "lifts_forced": len(forced),
        "lifts_forced_held": sum(e.success for e in forced),
    }


def aggregate(episodes: list[Episode]) -> dict:
    """Per object and overall: trials, successes, success_rate, Wilson interval,
    mean_regrasps, mean_force_n (over successful grasps). The set average is the mean of
    the per-object rates, as the paper's."""
    by_object: dict[str, list[Episode]] = defaultdict(list)
    for e in episodes:
        by_object[e.object_name].append(e)
    per_object = {name: episode_stats(eps) for name, eps in sorted(by_object.items())}
    overall = episode_stats(episodes)
    overall["set_average"] = float(np.mean([s["success_rate"] for s in per_object.values()]))
    return {"per_object": per_object, "overall": overall}


def markdown(results: dict[str, dict], set_name: str, paper_set: str | None = None) -> str:
    """``results``: policy name -> aggregate(). Objects as rows, one column per policy (the
    paper's table transposed, so that it fits a page), then the set's summary rows and the
    paper's averages for ``paper_set`` (default: ``set_name``)."""
    policies = list(results)
    objects = sorted({o for r in results.values() for o in r["per_object"]})
    header = "| Object | " + " | ".join(policies) + " |"
    rule = "|---|" + "---|" * len(policies)
    lines = [f"Table 2, reproduced on the `{set_name}` objects (simulation).", "", header, rule]
    for o in objects:
        cells = []
        for p in policies:
            s = results[p]["per_object"].get(o)
            cells.append(
                "-" if s is None else f"{s['success_rate']:.0%} ({s['successes']}/{s['trials']})"
            )
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    ov = {p: results[p]["overall"] for p in policies}
    paper = PAPER_TABLE2.get(paper_set or set_name, {})
    summary = [
        (
            "**Average** (Wilson 95%)",
            lambda o: f"**{o['set_average']:.1%}** [{o['wilson_low']:.0%}, {o['wilson_high']:.0%}]",
        ),
        ("Mean regrasps", lambda o: f"{o['mean_regrasps']:.2f}"),
        ("Mean force of successes (N)", lambda o: f"{o['mean_force_n']:.1f}"),
        ("Lifts chosen: held", lambda o: f"{o['lifts_chosen_held']} of {o['lifts_chosen']}"),
        ("Lifts forced: held", lambda o: f"{o['lifts_forced_held']} of {o['lifts_forced']}"),
    ]
    for label, fmt in summary:
        lines.append(f"| {label} | " + " | ".join(fmt(ov[p]) for p in policies) + " |")
    lines.append(
        "| Paper, real robot (average) | "
        + " | ".join(f"{paper[p]:.1f}%" if p in paper else "-" for p in policies)
        + " |"
    )
    return "\n".join(lines) + "\n"


def to_csv(results: dict[str, dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(
        [
            "policy",
            "object",
            "trials",
            "successes",
            "success_rate",
            "wilson_low",
            "wilson_high",
            "mean_regrasps",
            "mean_force_n",
        ]
    )
    for policy, r in results.items():
        for name, s in [*r["per_object"].items(), ("ALL", r["overall"])]:
            w.writerow(
                [
                    policy,
                    name,
                    s["trials"],
                    s["successes"],
                    f"{s['success_rate']:.4f}",
                    f"{s['wilson_low']:.4f}",
                    f"{s['wilson_high']:.4f}",
                    f"{s['mean_regrasps']:.3f}",
                    f"{s['mean_force_n']:.3f}",
                ]
            )
    return buf.getvalue()
