"""DESIGN.md's first layer: ttc_gym.safety runs on a robot with NumPy alone."""

import subprocess
import sys


def test_safety_imports_neither_mujoco_nor_gymnasium():
    code = (
        "import sys, ttc_gym.safety; "
        "bad = sorted(m for m in ('mujoco', 'gymnasium', 'torch', 'scipy') if m in sys.modules); "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
