"""The physics audit: each phenomenon a scenario in the simulation, with its numbers here.

These run on every built-in object where the issue says "every object" (the world issue's
audit, docs/sim.md); the others on the tests' own objects with the physical values stated.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from regrasp.sim.objects import BUILTIN_SETS, ObjectSpec, load_object_set
from regrasp.sim.resting import resting_quat
from regrasp.sim.world import World

PLACEMENTS = ((0.05, -0.04, 0.7), (-0.08, 0.06, -2.1))


@pytest.fixture(scope="module", params=BUILTIN_SETS)
def builtin_world(request):
    w = World(load_object_set(request.param))
    yield w
    w.close_renderer()


def test_every_builtin_object_rests_where_it_is_placed(builtin_world):
    """Set down at a pose, an object settles within 1 cm of it and then stays (below 2 mm
    more in the next second): nothing tips over into a roll, balls included (nothing pushes
    them)."""
    w = builtin_world
    moved = {}
    for spec in w.objects.objects:
        for x, y, yaw in PLACEMENTS:
            w.reset(spec.name, (x, y, yaw))
            settled = w.object_position()
            w._step_for(1.0)
            drift = np.linalg.norm(w.object_position()[:2] - settled[:2])
            moved[spec.name] = max(moved.get(spec.name, 0.0),
                                   float(np.hypot(settled[0] - x, settled[1] - y)))  # fmt: skip
            assert drift < 0.002, f"{spec.name} still moves after settling: {drift * 100:.2f} cm"
    far = {k: round(v * 100, 2) for k, v in moved.items() if v > 0.01}
    assert not far, f"objects that settled more than 1 cm from where they were put (cm): {far}"


def _spec(shape, size, com=(0.0, 0.0, 0.0)) -> ObjectSpec:
    return ObjectSpec("probe", shape, tuple(size), 0.1, 0.8, com_m=tuple(com))


def _up_axis(quat) -> np.ndarray:
    """The object-frame axis that points up when resting."""
    from regrasp.sim.objects import quat_to_mat

    return quat_to_mat(quat)[2]


def test_resting_orientation_is_the_potential_minimum():
    # A box and a cylinder stand as authored.
    assert resting_quat(_spec("box", (0.02, 0.03, 0.05)))[0] > 0.9999
    assert resting_quat(_spec("cylinder", (0.03, 0.06)))[0] > 0.9999
    # An ellipsoid stood on its longest axis lies down on its shortest (here x: 2 cm).
    up = _up_axis(resting_quat(_spec("ellipsoid", (0.02, 0.03, 0.05))))
    assert abs(up[0]) > math.cos(math.radians(3))
    # A cylinder whose centre of mass lies outside its footprint falls onto its side.
    up = _up_axis(resting_quat(_spec("cylinder", (0.01, 0.06), com=(0.015, 0.0, 0.0))))
    assert abs(up[2]) < math.sin(math.radians(10))
