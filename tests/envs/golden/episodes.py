"""Golden episodes of ``TrayCollab-v0``: every step's observation, reward, flags and info for a
fixed set of seeded episodes that together cover every shield, every human model, both sphere
sets, each interaction level, sensor noise and latency, and a tray that fills.

The file ``tray_collab_v0.json.gz`` beside this module was written by the code before the env
was reorganised (and rewritten since where the physics or the info changed on purpose: see the
git log); ``tests/envs/test_golden.py`` checks that today's code reproduces it bit for bit.
Where the physics changes on purpose, rewrite it once, in a commit of its own, with

    python -m tests.envs.golden.episodes --write

The file records the releases it was written with of the packages that decide the last bits
(:data:`ROUNDING`: MuJoCo's solver, NumPy's reductions, Numba's kernels), as
``{"versions": {...}, "episodes": [...]}``: bit for bit holds for those releases only (MuJoCo
4.2.0 rounds its contact solver differently and moves 2 of the 18 episodes by at most 4e-13 m).
The ``test`` extra pins the three releases; under any other release of them the test compares
within :data:`FLOAT_TOLERANCE` instead, and names the releases that differ.

The processor decides last bits too, under the very same releases: the file written on an
Intel machine with AVX-512 and read on an AMD EPYC with AVX2 (NumPy 2.4.6 dispatching
``X86_V3`` there, ``X86_V4`` before; OpenBLAS picks its kernels by processor as well) differed
in the last bits of all 18 episodes, every step within 1e-9 and every discrete value equal.
So the file records the processor it was written on (:func:`machine`): bit for bit holds on
that processor with those releases, and elsewhere the comparison is tolerant, naming why.
"""

from __future__ import annotations

import argparse
import base64
import gzip
import json
import math
import platform
from importlib.metadata import version
from pathlib import Path

import gymnasium as gym
import numpy as np
from ttc_gym.agents.scripted import make_planner

import ttc_gym  # noqa: F401  (registers TrayCollab-v0)

FILE = Path(__file__).with_name("tray_collab_v0.json.gz")

_BEFORE = {"joint_friction": True}

# (shield, human, sphere_set, interaction, planner, seed, extra env kwargs)
EPISODES = (
    ("ttc", "coworker:blind", "effector", "high", "nearest", 0, {}),
    ("iso", "coworker:blind", "whole_body", "medium", "random", 1, {}),
    ("fuzzy_iso", "coworker:blind", "effector", "low", "human_aware", 2, {}),
    ("none", "coworker:blind", "whole_body", "high", "random", 3, {}),
    ("ttc", "scripted:A", "whole_body", "high", "nearest", 4, {}),
    ("iso", "scripted:B", "effector", "high", "random", 5, {}),
    ("fuzzy_iso", "scripted:C", "whole_body", "medium", "nearest", 6, {}),
    ("ttc", "scripted:D", "effector", "low", "random", 7, {}),
    ("none", "scripted:E", "effector", "medium", "nearest", 8, {}),
    ("iso", "scripted:F", "whole_body", "low", "random", 9, {}),
    ("fuzzy_iso", "scripted:G", "effector", "high", "human_aware", 10, {}),
    ("ttc", "replay", "whole_body", "medium", "random", 11, {}),
    (
        "ttc",
        "coworker:blind",
        "effector",
        "high",
        "random",
        12,
        {"sensor_noise_std_m": 0.01, "sensor_latency_s": 0.05},
    ),
    ("iso", "coworker:blind", "effector", "high", "nearest", 13, {"tray_rows": 1, "tray_cols": 2}),
    # the reactive co-worker (the default human), from both populations
    ("ttc", "coworker", "effector", "high", "nearest", 14, {}),
    ("fuzzy_iso", "coworker", "whole_body", "medium", "human_aware", 15, {}),
    ("none", "coworker", "effector", "high", "random", 16, {"population": "test"}),
    # the 2 ms and the 5 ms physics of the results recorded before 10 ms became the default,
    # with the Gen3's joint friction of then (these two are the file's records of before
    # joint friction was dropped, to the bit)
    (
        "ttc",
        "coworker",
        "whole_body",
        "high",
        "nearest",
        17,
        {"substeps": 5, "joint_friction": True},
    ),
    ("iso", "coworker", "effector", "high", "nearest", 18, {"substeps": 2, "joint_friction": True}),
)
MAX_EPISODE_S = 20.0
ROUNDING = ("mujoco", "numpy", "numba")
"""The packages whose releases decide the episodes' last bits."""
FLOAT_TOLERANCE = 1e-9
"""Under another MuJoCo release than the file's: each float of the info within this (absolute,
and relative to its size), each observation element within 1e-6 of its size or this; every
other value (action, flags, counts, outcome) equal."""


def _plain(value):
    """A JSON-ready copy of an info value (arrays as lists, NumPy scalars as Python's)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def record(spec) -> list[dict]:
    """One episode's steps: observation (float32 bytes, base64), reward, flags, info."""
    shield, human, sphere_set, interaction, planner_name, seed, extra = spec
    env = gym.make(
        "TrayCollab-v0",
        shield=shield,
        human=human,
        sphere_set=sphere_set,
        interaction=interaction,
        max_episode_s=MAX_EPISODE_S if "tray_rows" not in extra else 30.0,
        **extra,
    )
    planner = make_planner(planner_name, env, seed)
    obs, info = env.reset(seed=seed)
    planner.reset(seed)
    steps = [{"obs": _b64(obs), "info": _plain(info)}]
    done = False
    while not done:
        action = planner.act(obs, env.unwrapped.action_masks())
        obs, reward, terminated, truncated, info = env.step(action)
        steps.append(
            {
                "action": int(action),
                "obs": _b64(obs),
                "reward": float(reward),
                "terminated": bool(terminated),
                "truncated": bool(truncated),
                "info": _plain(info),
            }
        )
        done = terminated or truncated
    env.close()
    return steps


def _floats32(text: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), np.float32)


def _b64(obs: np.ndarray) -> str:
    return base64.b64encode(np.asarray(obs, dtype=np.float32).tobytes()).decode()


def dumps(episodes: list[list[dict]]) -> str:
    """The canonical text (floats by repr, which reads back exactly; NaN and inf allowed)."""
    return json.dumps(episodes, sort_keys=True, separators=(",", ":"))


def versions() -> dict[str, str]:
    """The installed releases of the :data:`ROUNDING` packages."""
    return {name: version(name) for name in ROUNDING}


def machine() -> dict[str, str]:
    """The processor, as far as it decides rounding: its model name (``/proc/cpuinfo``, or
    :func:`platform.processor`), its architecture, and the highest SIMD targets NumPy
    dispatches to on it."""
    model = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # another NumPy layout: no dispatch to compare
        simd = "unknown"
    else:
        simd = ",".join(t for t in __cpu_dispatch__ if __cpu_features__.get(t))
    return {"arch": platform.machine(), "cpu": model, "numpy_simd": simd}


def load() -> tuple[dict[str, str], dict[str, str] | None, list[list[dict]]]:
    """The golden file: the releases it was written with (:func:`versions`), the processor
    (:func:`machine`; None in a file that did not record it), its episodes."""
    golden = json.loads(gzip.decompress(FILE.read_bytes()))
    return golden["versions"], golden.get("machine"), golden["episodes"]


def difference(now, then, exact: bool, where: str = "") -> str | None:
    """Where ``now`` (one step, as :func:`record` gives it) differs from ``then``: None if
    nowhere. ``exact``: bit for bit (the canonical text); else floats within
    :data:`FLOAT_TOLERANCE` (observations: float32, within 1e-6 of their size) and everything
    else equal."""
    if exact:
        return None if dumps(now) == dumps(then) else where or "the step"
    if isinstance(now, dict) and isinstance(then, dict):
        if now.keys() != then.keys():
            return f"{where}: keys {sorted(now.keys() ^ then.keys())}"
        for key in sorted(now):
            if key == "obs":
                a, b = (_floats32(x) for x in (now[key], then[key]))
                if a.shape != b.shape or not np.allclose(a, b, rtol=1e-6, atol=FLOAT_TOLERANCE):
                    return f"{where}/obs"
                continue
            found = difference(now[key], then[key], False, f"{where}/{key}")
            if found:
                return found
        return None
    if isinstance(now, list) and isinstance(then, list):
        if len(now) != len(then):
            return f"{where}: {len(now)} items against {len(then)}"
        for k, (a, b) in enumerate(zip(now, then, strict=True)):
            found = difference(a, b, False, f"{where}[{k}]")
            if found:
                return found
        return None
    if type(now) is float and type(then) is float:
        if now == then or (math.isnan(now) and math.isnan(then)):
            return None
        ok = math.isclose(now, then, rel_tol=FLOAT_TOLERANCE, abs_tol=FLOAT_TOLERANCE)
        return None if ok else f"{where}: {now!r} against {then!r}"
    return None if now == then and type(now) is type(then) else f"{where}: {now!r} against {then!r}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help=f"rewrite {FILE.name}")
    args = parser.parse_args(argv)
    episodes = [record(spec) for spec in EPISODES]
    if args.write:
        text = dumps({"versions": versions(), "machine": machine(), "episodes": episodes})
        FILE.write_bytes(gzip.compress(text.encode(), mtime=0))
        print(f"wrote {FILE} ({len(EPISODES)} episodes, {versions()}, {machine()})")
    else:
        recorded, on, golden = load()
        same = dumps(episodes) == dumps(golden)
        print(
            f"{'matches' if same else 'differs'} (file: {recorded} on {on}; running "
            f"{versions()} on {machine()})"
        )


if __name__ == "__main__":
    main()
