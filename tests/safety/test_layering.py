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


def _imported(module: str, candidates: tuple[str, ...]) -> str:
    code = (
        f"import sys, {module}; "
        f"print(','.join(sorted(m for m in {candidates!r} if m in sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_humans_are_numpy_only_and_the_sim_needs_no_gymnasium():
    assert _imported("ttc_gym.humans", ("mujoco", "gymnasium", "torch")) == ""
    assert _imported("ttc_gym.sim.cell", ("gymnasium", "torch", "stable_baselines3")) == ""
