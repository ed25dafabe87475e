"""The recipe's teacher and student (docs/model.md, "The learnable ceiling").

After the recipe's rounds: the privileged teacher on all their data (``train.teacher``;
validated on the same object fold as every model), then the student, the paper's network
trained on the same data for the final model's iterations with the teacher's scores of
planner-drawn actions beside the labels (``train.student``). The measurement adds the
student and the teacher (the paper's planner asking it: the ceiling) to Table 2, their
paired differences and the student's counterfactual replay.

RUN/models/teacher, models/student        the two models
RUN/table2/student, table2/ceiling        with --evaluate: their Table 2 runs
RUN/oracle_student                         the student's replay
"""

from __future__ import annotations

from pathlib import Path

TEACHER_MODEL, STUDENT_MODEL = "teacher", "student"
# What the measurement adds: (column, model folder under models/, policy recipe)
STUDENT_MEASURED = (("student", STUDENT_MODEL, "paper"), ("ceiling", TEACHER_MODEL, "paper"))
# and the paired differences it writes (A_minus_B_SET.json)
STUDENT_PAIRS = (
    ("student", "cylinder"),
    ("student", "vision"),
    ("student", "recipe"),
    ("ceiling", "cylinder"),
)
STUDENT_ORACLE = "oracle_student"


def build_teacher_and_student(recipe) -> Path:
    """The teacher and the student of ``recipe`` (a ``pipeline.recipe.Recipe`` whose rounds
    are built), each a stage kept on a rerun; returns the student's folder."""
    from regrasp.pipeline.recipe import VARIANT
    from regrasp.train.teacher import train_teacher

    s = recipe.s
    data = [recipe.data(k) for k in range(s.rounds + 1)]
    teacher = recipe.out / "models" / TEACHER_MODEL
    student = recipe.out / "models" / STUDENT_MODEL

    def fit() -> None:
        train_teacher(data, teacher, folds=s.folds, fold=0, replace=True)

    recipe.stages.run("train_teacher", teacher / "metrics.json", fit)
    recipe.train_model(
        "train_student", VARIANT, student, s.final_iterations, data, teacher=str(teacher)
    )
    return student


def student_lines(table2, oracle: dict) -> list[str]:
    """The teacher's and the student's validation figures and the student's replay, for
    table2.md."""
    import json

    out = []
    for name in (TEACHER_MODEL, STUDENT_MODEL):
        m = json.loads((table2.r.out / "models" / name / "metrics.json").read_text())
        out.append(
            f"- {name}, held-out training objects: accuracy {m['val_accuracy']:.1%} (chance "
            f"{m['chance']:.1%}), AUC {m['val_auc']:.3f}, within-state AUC "
            f"{m['val_within_state_auc']:.3f}"
        )
    out += [
        f"- student replay, {Path(k).stem}: first choice {v['policy_choice']:.1%}, best of "
        f"{table2.r.s.oracle_actions} {v['best_of_k']:.1%}, regret {100 * v['regret']:.1f}"
        for k, v in oracle.items()
    ]
    return out
