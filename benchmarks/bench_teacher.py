"""Teacher benchmark: the privileged teacher's scoring rate (actions per second) on this CPU.

    .venv/bin/python benchmarks/bench_teacher.py [--json] [--repeats N]

A teacher of the default config (`model.teacher.TeacherConfig`: 400 trees of at most 31
leaves) is fitted on 20,000 synthetic (state, action) rows of the features' shape, then
timed, medians of N repeats, one thread of numpy:
- a planner's decision: the paper's 5,000 candidates of one state (features and trees);
- a student's training step: 16 states x 32 drawn actions (``train.student.TeacherTargets``
  draws, features and trees, as training computes them).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier

from regrasp.model.teacher import FEATURE_NAMES, TeacherConfig, TreeTeacher, teacher_features
from regrasp.plan.bench import median_s
from regrasp.sim.config import PAPER_FORCE_SWEEP, PAPER_RANDOM_CANDIDATES, ActionRanges

BOX = np.array([0.03, 0.04, 0.06, 0.3, 0.8, 0.0, 0.0, 0.0, 0.0])


def synthetic(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    ranges = ActionRanges.from_config()
    obj = np.column_stack(
        [rng.normal(0, 0.01, (n, 2)), np.full(n, 0.06), np.ones(n), np.zeros((n, 3))]
    )
    grip = np.column_stack(
        [rng.normal(0, 0.01, (n, 2)), np.full(n, 0.07), rng.uniform(-1.5, 1.5, n)]
    )
    actions = rng.uniform(ranges.low, ranges.high, (n, 5))
    actions[:, 4] -= 12.0
    x = teacher_features(obj, grip, BOX, actions, 12.0)
    com_x, force = (x[:, FEATURE_NAMES.index(k)] for k in ("com_x_m", "force_after_n"))
    held = (np.abs(com_x) < 0.005 + rng.uniform(0, 0.01, n)) & (force > rng.uniform(4, 25, n))
    return x, held.astype(int)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--repeats", type=int, default=20)
    args = p.parse_args()
    rng = np.random.default_rng(0)
    x, y = synthetic(20_000, rng)
    clf = HistGradientBoostingClassifier(**TeacherConfig().to_dict(), early_stopping=False)
    teacher = TreeTeacher.from_sklearn(clf.fit(x, y))
    ranges = ActionRanges.from_config()
    n = PAPER_RANDOM_CANDIDATES + PAPER_FORCE_SWEEP
    candidates = rng.uniform(ranges.low, ranges.high, (n, 5))
    state = (np.array([0, 0, 0.06, 1, 0, 0, 0.0]), np.array([0, 0, 0.07, 0.3]), BOX)

    def decision() -> None:
        teacher.probability(teacher_features(*state, candidates, 12.0))

    student = rng.uniform(ranges.low, ranges.high, (16 * 32, 5))

    def student_step() -> None:
        teacher.probability(teacher_features(*state, student, 12.0))

    decision_s, step_s = median_s(decision, args.repeats), median_s(student_step, args.repeats)
    out = {
        "trees": len(teacher.roots),
        "depth": teacher.depth,
        "decision_ms": decision_s * 1e3,
        "decision_actions_per_s": n / decision_s,
        "student_step_ms": step_s * 1e3,
        "student_actions_per_s": len(student) / step_s,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(
        f"teacher ({out['trees']} trees, depth {out['depth']}): a decision's {n} candidates "
        f"{out['decision_ms']:.1f} ms ({out['decision_actions_per_s']:,.0f} actions/s); a "
        f"student step's 16 x 32 actions {out['student_step_ms']:.1f} ms "
        f"({out['student_actions_per_s']:,.0f} actions/s); medians of {args.repeats}"
    )


if __name__ == "__main__":
    main()
