"""TrayCollab-v0 reproduces its golden episodes bit for bit (see ``golden/episodes.py``): the
reorganisation of the env changed no observation, reward, flag or info of any step.

Bit for bit holds under the releases of MuJoCo, NumPy and Numba the file was written with
(the ``test`` extra pins them), on the processor it was written on; under another release of
any of them, or on another processor, the floats are compared within ``FLOAT_TOLERANCE``, and
a failure names the releases or the processor that differ."""

import base64
import copy
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.envs.golden.episodes import (
    EPISODES,
    FLOAT_TOLERANCE,
    ROUNDING,
    difference,
    load,
    machine,
    record,
    versions,
)

RECORDED_WITH, RECORDED_ON, GOLDEN = load()
ROOT = Path(__file__).resolve().parents[2]


def test_the_golden_file_covers_every_shield_human_sphere_set_and_level():
    shields, humans, sets, levels = (set(x) for x in list(zip(*EPISODES, strict=True))[:4])
    assert shields == {"ttc", "iso", "fuzzy_iso", "none"}
    assert humans == {"coworker", "coworker:blind", "replay", *(f"scripted:{c}" for c in "ABCDEFG")}
    assert sets == {"effector", "whole_body"} and levels == {"low", "medium", "high"}
    assert len(GOLDEN) == len(EPISODES)
    outcomes = {s["info"]["outcome"] for episode in GOLDEN for s in episode[1:]}
    assert {"placed", "taken", "resumed", "time_limit", "tray_full"} <= outcomes


@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib is Python 3.11's")
def test_the_test_extra_pins_the_releases_of_the_golden_file():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = {
        name: r for r in project["optional-dependencies"]["test"] for name in ROUNDING
        if re.match(rf"{name}\b", r)
    }  # fmt: skip
    assert pins == {name: f"{name}=={RECORDED_WITH[name]}" for name in ROUNDING}
    assert set(RECORDED_WITH) == set(ROUNDING)


@pytest.mark.parametrize(
    "index", range(len(EPISODES)), ids=lambda i: "-".join(map(str, EPISODES[i][:4]))
)
def test_each_golden_episode_is_reproduced_bit_for_bit(index):
    now, here = versions(), machine()
    exact = now == RECORDED_WITH and here == RECORDED_ON
    how = "bit for bit" if exact else f"within {FLOAT_TOLERANCE:g}"
    differ = [
        f"{k} {RECORDED_WITH[k]} in the file, {now[k]} here"
        for k in now
        if now[k] != RECORDED_WITH[k]
    ]
    if here != RECORDED_ON:
        differ.append(f"written on {RECORDED_ON}, run on {here}")
    releases = "; ".join(differ) or f"the file's releases: {RECORDED_WITH} on {here}"
    steps = record(EPISODES[index])
    assert len(steps) == len(GOLDEN[index]), f"{len(steps)} steps ({releases})"
    for k, (now, then) in enumerate(zip(steps, GOLDEN[index], strict=True)):
        found = difference(now, then, exact)
        assert found is None, f"step {k} differs {how} at {found} ({releases})"


def _obs(values) -> str:
    return base64.b64encode(np.asarray(values, np.float32).tobytes()).decode()


STEP = {
    "action": 3,
    "obs": _obs([0.25, -2.86e-7, 1.0]),
    "reward": -0.5,
    "terminated": False,
    "info": {"outcome": "placed", "min_separation_m": 0.3783953535554014, "stops": 1},
}


@pytest.mark.parametrize(
    ("path", "value", "tolerated"),
    [
        (("info", "min_separation_m"), 0.37839535355540344, True),  # MuJoCo 4.2.0's rounding
        (("info", "min_separation_m"), 0.378395365, False),  # 1.5e-8 m
        (("reward",), -0.5 + 1e-12, True),
        (("info", "stops"), 2, False),
        (("info", "stops"), 1.0, False),  # a count became a float
        (("info", "outcome"), "taken", False),
        (("action",), 4, False),
        (("terminated",), True, False),
        (("obs",), _obs([0.25, -2.8602796e-07, 1.0]), True),
        (("obs",), _obs([0.25, -2.86e-7, 1.001]), False),
        (("obs",), _obs([0.25, -2.86e-7]), False),
        (("info", "extra"), 0.0, False),
    ],
)
def test_the_tolerant_comparison_passes_rounding_and_nothing_else(path, value, tolerated):
    now = copy.deepcopy(STEP)
    where = now
    for key in path[:-1]:
        where = where[key]
    where[path[-1]] = value
    assert difference(STEP, STEP, exact=False) is None
    assert (difference(now, STEP, exact=False) is None) is tolerated
    assert difference(now, STEP, exact=True) is not None  # every case changes the step


def test_the_golden_file_records_the_processor_it_was_written_on():
    here = machine()
    assert set(here) == {"arch", "cpu", "numpy_simd"} and all(here.values())
    assert RECORDED_ON is not None and set(RECORDED_ON) == set(here)
