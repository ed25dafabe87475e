"""How far a model's predictions move between two readings of one physical state.

    python experiments/half_turn_probe.py MODEL_DIR [STATES]

On up to STATES (100) of the model's held-out grasp states with contact on both GelSights
(`evaluate.analyses.held_out_states`), 400 random regrasps each (the paper's ranges) are
scored on the state as recorded and on its half-turned twin: the gripper's yaw 180 degrees
on (towards the first grasps' range for a state outside it, away from it for one inside),
the two GelSights exchanged, the gripper-frame motion turned with it (`regrasp.model.symmetry`;
the world is the same, `tests/sim/test_world.py`). Printed: the mean absolute difference of
the calibrated probabilities, the median within-state Spearman correlation of the two
rankings, and how often the twin's best regrasp is in the recorded reading's top tenth. A
`half_turn` model gives 0, 1 and 100% by construction.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.stats import spearmanr

from regrasp import fields as F
from regrasp.evaluate.analyses import held_out_states
from regrasp.model.symmetry import half_turned_state
from regrasp.plan.actions import action_vectors, sample_candidates


def main(argv: list[str]) -> int:
    if len(argv) not in (1, 2):
        sys.exit(__doc__)
    _, scorer, states = held_out_states(argv[0], max_states=int(argv[1]) if argv[1:] else 100)
    rng = np.random.default_rng(0)
    moved, rho, top = [], [], []
    for s in states:
        c = sample_candidates(rng, 400, 0)
        p = []
        for view in (s, half_turned_state(s)):
            pose = view[F.POSE].numpy().astype(float)
            vec = action_vectors(c, pose, float(s[F.FORCE_BEFORE]))
            p.append(scorer.probabilities(scorer.encode(view), vec))
        moved.append(np.abs(p[1] - p[0]).mean())
        rho.append(spearmanr(p[0], p[1]).statistic if np.ptp(p[0]) and np.ptp(p[1]) else 1.0)
        top.append(p[0][np.argmax(p[1])] >= np.quantile(p[0], 0.9))
    print(
        f"{argv[0]}: {len(states)} states x 400 regrasps; mean |p - p_twin| "
        f"{np.mean(moved):.3f}; within-state Spearman {np.median(rho):.2f} (median); the "
        f"twin's best in the recorded top tenth {np.mean(top):.0%}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
