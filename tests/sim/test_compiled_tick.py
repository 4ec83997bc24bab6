"""The cell's compiled physics half (ttc_gym.sim.compiled_tick, ttc_gym.sim.mjc): available with
the pinned MuJoCo, the same states as the Python tick bit for bit, under every shield and sphere
set, through copies and bad readings."""

import copy
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ttc_gym  # noqa: F401  (registers TrayCollab-v0)
from ttc_gym.sim import compiled_tick, mjc
from ttc_gym.sim.cell import Cell
from ttc_gym.sim.kernels import advance_path, tcp_state


def test_the_compiled_physics_is_available_with_the_pinned_mujoco():
    """MuJoCo's C library is found beside its bindings and loads for Numba, and the bindings
    still have the private ``_address`` the kernels are handed (a MuJoCo release that renames
    it fails here, by name, instead of silently taking the slower path)."""
    assert mjc.AVAILABLE, mjc.UNAVAILABLE_REASON
    assert mjc.library_path() is not None and "mujoco" in mjc.library_path().name
    c = Cell("ttc")
    assert c.compiled
    m_addr, d_addr = mjc.addresses(c.model, c.data)
    assert m_addr > 0 and d_addr > 0 and m_addr != d_addr


def test_the_environment_variable_chooses_the_python_tick(monkeypatch):
    monkeypatch.setenv(compiled_tick.ENV_VAR, "0")
    assert not compiled_tick.enabled() and not Cell("ttc").compiled
    monkeypatch.setenv(compiled_tick.ENV_VAR, "1")
    assert compiled_tick.enabled() and Cell("ttc").compiled


def test_the_kernels_step_the_data_the_bindings_step():
    """tick_begin's mj_step1 runs on the very mjData the bindings hand over: the kinematics it
    leaves, and the TCP it reads from them, are those of the bindings' mj_step1 on a copy."""
    c = Cell("ttc")
    m = c.model
    c.move_to([0.5, 0.1, 0.25])
    for _ in range(30):
        c.tick([0.85, 0.22, 0.12], [0.0, 0.0, 0.0])
    twin = mujoco.MjData(m)
    mujoco.mj_copyData(twin, m, c.data)
    mujoco.mj_step1(m, twin)
    body, *state = compiled_tick.tick_begin(
        *mjc.addresses(m, c.data), c.data.mocap_pos, c._hand_mocap, c.data.site_xpos,
        c.data.cvel, c.data.subtree_com, c._tick_ids, out := np.zeros(6), 0.0, 0.0, 0.0, False,
    )  # fmt: skip
    assert np.array_equal(c.data.site_xpos, twin.site_xpos)
    assert np.array_equal(c.data.cvel, twin.cvel)
    assert np.array_equal(body, twin.site_xpos[c._body_sites])
    p, v = c.sensing.tcp_floats()
    assert out.tolist() == p + v == state
    assert np.linalg.norm(v) > 1e-3  # the arm was moving: the velocity is not a trivial zero


def _episode(shield, sphere_set, compiled, monkeypatch, decisions=12, seed=5, **kwargs):
    monkeypatch.setenv(compiled_tick.ENV_VAR, "1" if compiled else "0")
    env = gym.make(
        "TrayCollab-v0", shield=shield, sphere_set=sphere_set, interaction="high", **kwargs
    )
    assert env.unwrapped.cell.compiled == compiled
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs, info["action_mask"]]
    for _ in range(decisions):
        a = rng.choice(np.flatnonzero(env.unwrapped.action_masks()))
        obs, r, term, trunc, info = env.step(a)
        trace += [obs, np.array([r, info["sim_time_s"], info["min_separation_m"]])]
        if term or trunc:
            break
    d = env.unwrapped.data
    trace += [d.qpos, d.qvel, d.ctrl, np.array([d.time])]
    env.close()
    return [np.asarray(x, dtype=np.float64).copy() for x in trace]


@pytest.mark.parametrize(
    "shield, sphere_set, kwargs",
    [
        ("ttc", "effector", {}),
        ("iso", "whole_body", {}),
        ("fuzzy_iso", "effector", {"substeps": 2}),
        ("ttc_scaled", "effector", {}),
        ("none", "effector", {}),
    ],
)
def test_the_compiled_and_python_ticks_give_the_same_episode_bit_for_bit(
    shield, sphere_set, kwargs, monkeypatch
):
    fast = _episode(shield, sphere_set, True, monkeypatch, **kwargs)
    slow = _episode(shield, sphere_set, False, monkeypatch, **kwargs)
    assert len(fast) == len(slow) > 10
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def test_a_bad_reading_and_a_copy_tick_alike_on_both_paths(monkeypatch):
    """A non-finite hand stops the robot and moves nothing on either path; a deep copy of a
    compiled cell ticks its own data (the original does not move) and continues as the
    original does."""
    runs = []
    for compiled in (True, False):
        monkeypatch.setenv(compiled_tick.ENV_VAR, "1" if compiled else "0")
        c = Cell("ttc")
        c.move_to([0.5, 0.1, 0.25])
        ticks = [c.tick([0.85, 0.22, 0.12], [0.0, 0.0, 0.0]) for _ in range(20)]
        bad = c.tick([math.nan, 0.2, 0.1], [0.0, 0.0, 0.0])
        assert bad.stopped and math.isnan(bad.separation_m)
        assert c.data.mocap_pos[c._hand_mocap].tolist() == [0.85, 0.22, 0.12]
        twin = copy.deepcopy(c)
        frozen = c.data.qpos.copy()
        for _ in range(15):
            twin.tick([0.85, 0.22, 0.12], [0.0, 0.0, 0.0])
        assert np.array_equal(c.data.qpos, frozen)  # the copy stepped its own data
        for _ in range(15):
            c.tick([0.85, 0.22, 0.12], [0.0, 0.0, 0.0])
        assert np.array_equal(c.data.qpos, twin.data.qpos)
        runs.append((ticks[-1].tcp_m, ticks[-1].robot_spheres_m, c.data.qpos.copy()))
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a, b)


def _path_reference(s, length, speed, limit, nominal, accel, dt):
    """The controller's path speed as plain Python floats (the code the kernel replaced)."""
    remaining = length - s
    target = min(limit, nominal, math.sqrt(2.0 * accel * max(remaining, 0.0)))
    step = accel * dt
    speed = min(target, speed + step) if target >= speed else max(target, speed - step)
    s = min(s + speed * dt, length)
    if length - s <= 1e-9 and speed < step:
        speed = 0.0
    return s, speed


def test_advance_path_by_hand():
    """From rest, 1 m to go, 1 m/s^2 at 100 Hz: 0.01 m/s after one tick, 0.1 mm travelled.
    Cruising 0.2 m/s with 5 mm to go: the braking speed sqrt(2 * 1 * 0.005) = 0.1 m/s caps the
    target, and the speed falls by one step, 0.19 m/s. At the end with a crawl below one step:
    at rest at the goal."""
    path = np.array([0.0, 1.0, 0.0])
    advance_path(path, 0.2, 0.2, 1.0, 0.01)
    assert path.tolist() == [pytest.approx(1e-4), 1.0, pytest.approx(0.01)]
    path = np.array([0.995, 1.0, 0.2])
    advance_path(path, 0.2, 0.2, 1.0, 0.01)
    assert path[2] == pytest.approx(0.19) and path[0] == pytest.approx(0.995 + 0.0019)
    path = np.array([1.0 - 1e-12, 1.0, 0.005])
    advance_path(path, 0.2, 0.2, 1.0, 0.01)
    assert path.tolist() == [1.0, 1.0, 0.0]


_f = st.floats(0.0, 2.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(s=_f, length=_f, speed=st.floats(0.0, 0.3), limit=st.sampled_from([0.0, 0.07, 0.2, 0.3]))
def test_advance_path_is_the_plain_float_code_bit_for_bit(s, length, speed, limit):
    s = min(s, length)
    path = np.array([s, length, speed])
    advance_path(path, limit, 0.2, 1.0, 0.01)
    assert (path[0], path[2]) == _path_reference(s, length, speed, limit, 0.2, 1.0, 0.01)
    assert path[1] == length


def test_tcp_state_is_v_plus_w_cross_r():
    """A hand-built body: spatial velocity (w, v) = ((0, 0, 1), (1, 0, 0)) about the subtree's
    centre of mass at the origin, the site at (0, 1, 0): v + w x r = (1, 0, 0) + (-1, 0, 0)."""
    site_xpos = np.array([[0.0, 1.0, 0.0]])
    cvel = np.array([[0.0, 0.0, 1.0, 1.0, 0.0, 0.0]])
    com = np.zeros((1, 3))
    out = np.full(6, np.nan)
    tcp_state(site_xpos, cvel, com, 0, 0, 0, out)
    assert out.tolist() == [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]


_OVERFLOW = """
import mujoco, numba
from ttc_gym.sim import mjc
body = '<body pos="0 0 {}"><freejoint/><geom size=".1"/></body>'
bodies = "".join(body.format(k * 0.01) for k in range(20))
xml = f'<mujoco><size memory="25K"/><worldbody>{bodies}</worldbody></mujoco>'
m = mujoco.MjModel.from_xml_string(xml)
try:
    mujoco.mj_step(m, mujoco.MjData(m))
except mujoco.FatalError as exc:
    print("bindings raised FatalError", flush=True)
@numba.njit
def step(a, b):
    mjc.mj_step(a, b)
d = mujoco.MjData(m)  # held: an address does not keep its data alive
step(*mjc.addresses(m, d))
print("not reached", flush=True)
"""


def test_an_error_inside_mujoco_raises_through_the_bindings_and_ends_a_kernels_process(tmp_path):
    """What ttc_gym.sim.mjc's docstring says of MuJoCo's errors (here a stack overflow of a
    model given too little memory, which no valid cell reaches): the bindings raise
    mujoco.FatalError; called from a kernel, MuJoCo prints its message and ends the process
    with status 1, as in a C program."""
    import subprocess
    import sys

    # in a folder of its own: MuJoCo appends its errors to MUJOCO_LOG.TXT in the working folder
    proc = subprocess.run(
        [sys.executable, "-c", _OVERFLOW], capture_output=True, text=True, timeout=120,
        cwd=tmp_path,
    )  # fmt: skip
    assert "bindings raised FatalError" in proc.stdout and "not reached" not in proc.stdout
    assert proc.returncode == 1
    assert "ERROR: mj_stackAlloc: out of memory" in proc.stdout + proc.stderr
    assert "mj_stackAlloc" in (tmp_path / "MUJOCO_LOG.TXT").read_text()
