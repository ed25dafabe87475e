"""Simulated visuo-tactile grasping world (MuJoCo physics and rendering, Taxim GelSights).

Importing this package registers the Gymnasium id ``regrasp/Regrasp-v0``.
"""

import gymnasium as gym

import regrasp  # noqa: F401  (sets MUJOCO_GL before MuJoCo is imported)

ENV_ID = "regrasp/Regrasp-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="regrasp.sim.env:RegraspEnv")
