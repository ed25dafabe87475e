"""regrasp: learning to grasp and regrasp from vision and touch (Calandra et al., RA-L 2018)."""

import os

# MuJoCo picks its OpenGL backend when it is first imported: headless EGL unless the user chose.
os.environ.setdefault("MUJOCO_GL", "egl")
# JAX (Taxim's backend) must not grab a GPU it was not asked for, nor preallocate its memory.
os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")

__version__ = "0.1.0"
