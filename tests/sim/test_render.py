"""Rendering in a process that also runs a model."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import regrasp
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World
w = World(load_object_set({objects!r}))
w.reset("cup")
import torchvision  # after the OpenGL context: crashed before the renderer preloaded it
print(w.front_rgb().shape)
"""


def test_a_model_can_be_loaded_after_the_world_renders():
    objects = str(Path(__file__).parents[1] / "fixtures" / "test_objects.yaml")
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(objects=objects)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "(128, 128, 3)" in result.stdout
