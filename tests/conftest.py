"""Test-wide setup: headless OpenGL for the rendering tests (before anything imports mujoco)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
