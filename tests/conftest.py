"""Shared fixtures. Building Taxim and compiling its JAX kernels costs seconds, so one World
per session serves every test that does not need its own configuration."""

from __future__ import annotations

from pathlib import Path

import pytest

import regrasp  # noqa: F401  (sets MUJOCO_GL before MuJoCo is imported)
from regrasp.sim.objects import load_object_set

TEST_OBJECTS = Path(__file__).parent / "data" / "test_objects.yaml"


@pytest.fixture(scope="session")
def test_objects():
    return load_object_set(TEST_OBJECTS)


@pytest.fixture(scope="session")
def world(test_objects):
    from regrasp.sim.world import World

    w = World(test_objects)
    yield w
    w.close_renderer()
