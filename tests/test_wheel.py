"""The distribution as a user installs it: a wheel built from the sources, installed into a
virtual environment of its own outside the checkout, makes the env, steps it and runs one
``ttc-gym bench`` episode; it installs one top-level import name, ``ttc_gym``.

The new environment reaches the test environment's dependencies (NumPy, MuJoCo, Gymnasium...)
through a ``.pth`` line, which Python reads as a path and not as a site folder: the editable
install of the checkout there is not loaded, so only the wheel's ``ttc_gym`` can be imported.
Nothing is downloaded (``--no-index``, no build isolation).
"""

import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
SOURCES = ("pyproject.toml", "README.md", "ttc_gym", "agents", "benchmarks", "assets")
DATA = (
    "ttc_gym/assets/cell.xml",
    "ttc_gym/assets/gen3.xml",
    "ttc_gym/assets/hand_replay_sample.csv",
    "ttc_gym/agents/models/ppo_ttc_high/model.zip",
    "ttc_gym/agents/models/ppo_iso_high/model.zip",
    "ttc_gym/agents/models/ppo_ttc_high_fetch/model.zip",
    "ttc_gym/agents/hyperparams/maskable_ppo.yml",
    "ttc_gym/benchmarks/schemas/paper_eval1.json",
)


def _run(cmd, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the sources (the checkout gets no build/ folder)."""
    src = tmp_path_factory.mktemp("src")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=ignore)
        else:
            shutil.copy2(path, src / name)
    dist = tmp_path_factory.mktemp("dist")
    _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index"]
        + ["-q", "-w", str(dist), str(src)]
    )
    (found,) = dist.glob("ttc_gym-*.whl")
    return found


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A virtual environment with the wheel installed and the test environment's dependencies
    on its path; returns its ``bin`` folder."""
    target = tmp_path_factory.mktemp("venv")
    _run([sys.executable, "-m", "venv", "--without-pip", str(target)])
    python = target / "bin" / "python"
    purelib = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = Path(_run([str(python), "-c", purelib]).stdout.strip())
    (site / "_ttc_gym_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps"]
        + ["--no-index", str(wheel)]
    )
    return target / "bin"


def test_the_wheel_installs_ttc_gym_alone_with_its_data_files(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == {"ttc_gym"}
    assert set(DATA) <= set(names)
    assert "ttc_gym/agents/scripted.py" in names and "ttc_gym/benchmarks/cli.py" in names
    assert not any("tests/" in n or "__pycache__" in n for n in names)


CHECK = """
import pathlib, sys
import gymnasium as gym, numpy as np
import ttc_gym
from ttc_gym.humans.replay import SAMPLE
from ttc_gym.utils.resources import data_path
prefix = pathlib.Path(sys.prefix).resolve()
assert pathlib.Path(ttc_gym.__file__).resolve().is_relative_to(prefix), ttc_gym.__file__
assert SAMPLE.resolve().is_relative_to(prefix) and SAMPLE.is_file()
assert data_path("ttc_gym.agents", "models", "ppo_ttc_high", "model.zip").is_file()
env = gym.make("TrayCollab-v0")
obs, info = env.reset(seed=0)
action = int(np.flatnonzero(env.unwrapped.action_masks())[0])
obs, reward, terminated, truncated, info = env.step(action)
assert env.observation_space.contains(obs) and np.isfinite(reward)
from ttc_gym.sim import mjc
assert env.unwrapped.cell.compiled, mjc.UNAVAILABLE_REASON  # MuJoCo's C library found
assert env.unwrapped.cell._whole is not None  # the tick in one compiled call, the shield in it
print("ok", ttc_gym.__file__)
"""


def test_the_installed_wheel_makes_and_steps_the_env_from_outside_the_checkout(venv, tmp_path):
    proc = _run([str(venv / "python"), "-c", CHECK], cwd=tmp_path)
    assert proc.stdout.startswith("ok ") and str(ROOT) not in proc.stdout


def test_the_installed_console_script_runs_a_bench_episode(venv, tmp_path):
    out = tmp_path / "bench"
    args = ["bench", "--shields", "ttc", "--planners", "nearest", "--episodes", "1"]
    args += ["--max-episode-s", "5", "--workers", "1", "--out", str(out), "--no-progress"]
    proc = _run([str(venv / "ttc-gym"), *args], cwd=tmp_path)
    assert "1 episodes run" in proc.stderr and "| ttc | 1 |" in proc.stdout
    assert (out / "episodes.csv").read_text().count("\n") == 2
    assert _run([str(venv / "ttc-gym"), "--help"], cwd=tmp_path).stdout.startswith("usage: ttc-gym")
