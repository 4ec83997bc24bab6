"""DESIGN.md's layers: each imports only the layers above it; the safety core is NumPy alone."""

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).parents[2] / "ttc_gym"


def imports_of(folder: str) -> set[str]:
    """Top-level names of every module imported by the .py files under ttc_gym/<folder>."""
    names = set()
    for path in (PACKAGE / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names.add(node.module)
    return names


def roots(names: set[str]) -> set[str]:
    return {n.split(".")[0] for n in names}


def test_safety_code_imports_numpy_and_itself_only():
    names = imports_of("safety")
    assert roots(names) <= {
        "ttc_gym",
        "numpy",
        "math",
        "dataclasses",
        "typing",
        "abc",
        "enum",
        "__future__",
        "functools",
        "collections",
        "itertools",
    }
    assert not any(n.startswith(("ttc_gym.sim", "ttc_gym.envs", "ttc_gym.humans")) for n in names)


def test_humans_use_no_simulator_and_the_sim_no_environment():
    assert not roots(imports_of("humans")) & {"mujoco", "gymnasium", "torch"}
    assert not any(n.startswith(("ttc_gym.sim", "ttc_gym.envs")) for n in imports_of("humans"))
    assert not roots(imports_of("sim")) & {"gymnasium", "torch", "stable_baselines3"}
    assert not any(n.startswith("ttc_gym.envs") for n in imports_of("sim"))


def _imported(module: str, candidates: tuple[str, ...]) -> str:
    code = (
        f"import sys, {module}; "
        f"print(','.join(sorted(m for m in {candidates!r} if m in sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_importing_the_safety_core_pulls_no_simulator_or_learning_stack():
    """On a robot: `import ttc_gym.safety` loads no MuJoCo, torch or SciPy (the package root
    registers the environment with Gymnasium's registry, which is light)."""
    assert _imported("ttc_gym.safety", ("mujoco", "torch", "scipy", "stable_baselines3")) == ""
    assert _imported("ttc_gym.humans", ("mujoco", "torch")) == ""
