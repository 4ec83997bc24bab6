"""DESIGN.md's layers, across the whole repository: each package imports only the layers below
it; the safety core is NumPy alone; importing it loads neither a simulator nor Gymnasium."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]

# (import name, folder in the repository), lowest layer first.
LAYERS = (
    ("ttc_gym.utils", "ttc_gym/utils"),
    ("ttc_gym.safety", "ttc_gym/safety"),
    ("ttc_gym.humans", "ttc_gym/humans"),
    ("ttc_gym.sim", "ttc_gym/sim"),
    ("ttc_gym.envs", "ttc_gym/envs"),
    ("ttc_gym.agents", "agents"),
    ("ttc_gym.benchmarks", "benchmarks"),
)
STDLIB_AND_NUMPY = {
    "numpy", "math", "dataclasses", "typing", "abc", "enum", "__future__", "functools",
    "collections", "itertools", "numbers", "bisect",
}  # fmt: skip


def imports_of(folder: str) -> set[str]:
    """Every module name imported (at any depth, absolute) by the .py files under ``folder``."""
    names = set()
    for path in (ROOT / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                assert node.level == 0, f"{path}: relative import (the layers read absolute ones)"
                names.add(node.module)
    return names


def layer_of(name: str) -> int | None:
    """The layer index of a ``ttc_gym`` module name; the package root and its data count as 0."""
    for i, (package, _) in enumerate(LAYERS):
        if name == package or name.startswith(package + "."):
            return i
    return 0 if name == "ttc_gym" or name.startswith("ttc_gym.assets") else None


def roots(names: set[str]) -> set[str]:
    return {n.split(".")[0] for n in names}


def test_every_folder_is_a_layer():
    top = {p.parent.name for p in (ROOT / "ttc_gym").glob("*/__init__.py")}
    assert top == {f.split("/")[1] for _, f in LAYERS if f.startswith("ttc_gym/")}
    assert {"agents", "benchmarks"} <= {f for _, f in LAYERS}


@pytest.mark.parametrize(("index", "layer"), list(enumerate(LAYERS)), ids=[p for p, _ in LAYERS])
def test_each_layer_imports_only_the_layers_below_it(index, layer):
    package, folder = layer
    ours = {n for n in imports_of(folder) if n == "ttc_gym" or n.startswith("ttc_gym.")}
    upward = sorted(n for n in ours if (layer_of(n) or 0) > index)
    assert not upward, f"{package} imports from higher layers: {upward}"
    unknown = sorted(n for n in ours if layer_of(n) is None)
    assert not unknown, f"{package} imports modules that belong to no layer: {unknown}"


def test_safety_and_utils_import_numpy_and_the_standard_library_only():
    assert roots(imports_of("ttc_gym/safety")) <= STDLIB_AND_NUMPY | {"ttc_gym"}
    allowed = STDLIB_AND_NUMPY | {"ttc_gym", "argparse", "os", "sys", "tempfile", "pathlib", "json"}
    allowed |= {"contextlib", "hashlib"}  # the kernels' cache stamp (utils/jit.py)
    allowed |= {"types"}  # utils.jit.specialize copies a function (types.FunctionType)
    # the compiled kernels' njit (utils/jit.py, for humans/ and sim/) imports Numba, and the
    # safety core never imports it
    assert roots(imports_of("ttc_gym/utils")) - allowed <= {"importlib", "scipy", "numba"}
    assert "ttc_gym.utils.jit" not in imports_of("ttc_gym/safety")


def test_humans_use_no_simulator_and_the_sim_no_environment():
    assert not roots(imports_of("ttc_gym/humans")) & {"mujoco", "gymnasium", "torch"}
    assert not roots(imports_of("ttc_gym/sim")) & {"gymnasium", "torch", "stable_baselines3"}


def _imported(code: str, candidates: tuple[str, ...]) -> str:
    code += f"; import sys; print(','.join(sorted(m for m in {candidates!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


HEAVY = ("gymnasium", "mujoco", "torch", "scipy", "stable_baselines3")


def test_importing_the_safety_core_pulls_no_simulator_gymnasium_or_learning_stack():
    """On a robot: ``import ttc_gym.safety`` loads NumPy and the standard library only."""
    assert _imported("import ttc_gym.safety", (*HEAVY, "numba")) == ""
    assert _imported("import ttc_gym.humans", HEAVY) == ""
    assert _imported("import ttc_gym", HEAVY) == ""


@pytest.mark.parametrize(
    "code",
    [
        "import ttc_gym, gymnasium as gym",  # the package first: registered when Gymnasium loads
        "import gymnasium as gym, ttc_gym",  # Gymnasium first: registered at once
        "import ttc_gym.safety; import gymnasium as gym",
        "import gymnasium as gym",  # then make's 'module:id' imports the package itself
    ],
)
def test_the_env_is_registered_whichever_is_imported_first(code):
    env_id = "ttc_gym:TrayCollab-v0" if code == "import gymnasium as gym" else "TrayCollab-v0"
    code += f"; print(type(gym.make({env_id!r}).unwrapped).__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "TrayCollabEnv"
