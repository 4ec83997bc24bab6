"""Test-wide setup, before anything imports MuJoCo, Matplotlib or Ray.

- Headless OpenGL for the rendering tests (``MUJOCO_GL=egl``).
- A home folder of the run's own: the tests read nothing from the user's ``~`` (a Ray token, a
  Matplotlib or torch cache) and write nothing there, so a run on a developer's machine proves
  what a fresh machine would. Ray's variables of the user's shell are dropped too.
- Under pytest-xdist (``-n auto --dist loadgroup``, as the README runs the suite), the tests
  that use the local Ray cluster share one worker, and so one cluster.
- The package's compiled kernels are compiled once, by the process that starts the run, before
  any worker or subprocess needs them (:func:`pytest_configure`).
- The run fails if it leaves a file in the checkout that git sees (a new file, or a tracked one
  changed; ignored ones such as caches aside): tests write under their ``tmp_path``
  (:func:`pytest_sessionfinish`).
"""

import atexit
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

_HOME = tempfile.mkdtemp(prefix="ttc-gym-tests-home-")
atexit.register(shutil.rmtree, _HOME, ignore_errors=True)
os.environ["HOME"] = _HOME
for _name, _sub in (
    ("XDG_CACHE_HOME", ".cache"),
    ("XDG_CONFIG_HOME", ".config"),
    ("XDG_DATA_HOME", ".local/share"),
    ("MPLCONFIGDIR", ".config/matplotlib"),
):
    os.environ[_name] = os.path.join(_HOME, _sub)
for _name in [k for k in os.environ if k.startswith("RAY_")]:
    del os.environ[_name]


def pytest_collection_modifyitems(config, items):
    """The Ray cluster's tests in one xdist group: one worker starts one head node for them."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        if "ray_cluster" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("ray"))


ROOT = Path(__file__).resolve().parents[1]


def checkout_state(root: Path = ROOT) -> set[str] | None:
    """What ``git status`` reports of the checkout at ``root`` (new files one by one, ignored
    ones aside), or None where it is not a git checkout or git is missing."""
    try:
        proc = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=all"],
            capture_output=True, text=True, timeout=60, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return set(proc.stdout.splitlines()) if proc.returncode == 0 else None


_BEFORE = pytest.StashKey[set | None]()
"""The checkout's state when the run started (:func:`checkout_state`)."""


def pytest_configure(config):
    """Compile the package's Numba kernels into their cache once, in the process that starts
    the run (not in an xdist worker), before the workers and the subprocesses they start (pools,
    Ray workers) need them. In a clean clone the cache is empty, and each process that steps an
    env would otherwise compile them itself, several at once: some 10-15 s of CPU each, where
    loading the cache takes about 0.3 s; the suite's first run took 540 s against 300 s for the
    next. With the cache filled this costs a second or two. Also records the checkout's state
    for :func:`pytest_sessionfinish`."""
    if hasattr(config, "workerinput"):
        return
    config.stash[_BEFORE] = checkout_state()
    try:
        import gymnasium as gym

        import ttc_gym  # noqa: F401  (registers TrayCollab-v0)

        cells = [(s, b) for s in ("ttc", "iso", "fuzzy_iso") for b in ("effector", "whole_body")]
        for shield, sphere_set in [*cells, ("none", "effector")]:
            env = gym.make("TrayCollab-v0", shield=shield, sphere_set=sphere_set)
            env.reset(seed=0)
            env.step(0)
            env.close()
    except Exception:  # a broken env fails its own tests, with their own messages
        pass


def pytest_sessionfinish(session, exitstatus):
    """Fail the run (in the process that started it) if the checkout has files git sees now
    that it did not have at the start: a test wrote into the checkout instead of its
    ``tmp_path`` (MuJoCo, for one, appends its errors to ``MUJOCO_LOG.TXT`` in the working
    folder)."""
    config = session.config
    if hasattr(config, "workerinput"):
        return
    before = config.stash.get(_BEFORE, None)
    after = checkout_state()
    if before is None or after is None:
        return
    left = sorted(after - before)
    if left:
        reporter = config.pluginmanager.get_plugin("terminalreporter")
        message = "the tests left files in the checkout: " + "; ".join(left)
        if reporter is not None:
            reporter.write_line(message, red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
