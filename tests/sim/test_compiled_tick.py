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
from ttc_gym.safety import make_shield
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


def _episode(shield, sphere_set, compiled, monkeypatch, decisions=12, seed=5, whole=True, **kwargs):
    monkeypatch.setenv(compiled_tick.ENV_VAR, "1" if compiled else "0")
    env = gym.make(
        "TrayCollab-v0", shield=shield, sphere_set=sphere_set, interaction="high", **kwargs
    )
    cell = env.unwrapped.cell
    assert cell.compiled == compiled
    cell.compiled_shield = whole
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
    # the path the ticks took: one compiled call, or the shield in Python
    trace.append(np.array([cell._whole is not None]))
    env.close()
    return [np.asarray(x, dtype=np.float64).copy() for x in trace]


@pytest.mark.parametrize(
    "shield, sphere_set, whole, kwargs",
    [
        ("ttc", "effector", True, {}),
        ("ttc", "effector", False, {}),
        ("iso", "whole_body", True, {}),
        ("fuzzy_iso", "whole_body", True, {"shield_params": {"surface_distance": False}}),
        ("ttc", "whole_body", False, {}),
        ("iso", "effector", True, {"speed_mode": "magnitude"}),
        ("fuzzy_iso", "effector", True, {"substeps": 2}),
        ("fuzzy_iso", "effector", False, {}),
        ("ttc_scaled", "effector", False, {}),
        ("none", "effector", True, {}),
    ],
)
def test_the_compiled_and_python_ticks_give_the_same_episode_bit_for_bit(
    shield, sphere_set, whole, kwargs, monkeypatch
):
    """The compiled tick in one call (the shield's decision and Algorithm 1 inside: ``whole``),
    or in two halves around the shield in Python (whole-body sets, a speed-scaling shield, or
    ``compiled_shield`` off), against the Python tick."""
    kw = dict(kwargs)
    if "speed_mode" in kw:
        kw["shield_params"] = {"speed_mode": kw.pop("speed_mode")}
    fast = _episode(shield, sphere_set, True, monkeypatch, whole=whole, **kw)
    slow = _episode(shield, sphere_set, False, monkeypatch, **kw)
    assert fast[-1].tolist() == [whole] and slow[-1].tolist() == [False]
    assert len(fast) == len(slow) > 10
    for a, b in zip(fast[:-1], slow[:-1], strict=True):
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


# -- the shield's decision and Algorithm 1 inside the compiled tick ---------------------------

_SHIELDS = {
    "ttc": lambda: make_shield("ttc"),
    "ttc_1s_wide": lambda: make_shield("ttc", ttstop_s=1.0, robot_radius_m=0.08),
    "iso": lambda: make_shield("iso"),
    "iso_centres_clamped": lambda: make_shield(
        "iso", surface_distance=False, speed_mode="directed_clamped", intrusion_m=0.05
    ),
    "iso_magnitude_vs": lambda: make_shield("iso", speed_mode="magnitude", stopping_speed_mps=0.3),
    "fuzzy_iso": lambda: make_shield("fuzzy_iso"),
    "fuzzy_iso_centres": lambda: make_shield("fuzzy_iso", surface_distance=False),
    "none": lambda: make_shield("none"),
}
_x = st.one_of(
    st.floats(-1.0, 1.0, allow_nan=False),
    st.sampled_from([0.0, -0.0, 0.05, 1e-300, 1e200, -1e200, math.inf, -math.inf, math.nan]),
)


def _decide_compiled(shield, pair):
    args = compiled_tick.shield_args(shield)
    return compiled_tick.pair_decision(args[0], args[1], np.array(pair, dtype=float), *args[2:])


@settings(max_examples=400, deadline=None)
@given(
    name=st.sampled_from(sorted(_SHIELDS)),
    pair=st.lists(st.lists(_x, min_size=3, max_size=3), min_size=4, max_size=4),
    near=st.booleans(),
)
def test_the_compiled_pair_decision_is_the_shields_decide_bit_for_bit(name, pair, near):
    """On random pairs (near: the hand within a few cm of the TCP, where the criteria fire),
    with zeros, tiny, huge and non-finite readings mixed in: where the kernel decides, value
    and threshold are the single-pair ``decide``'s to the bit, and so the stop; it leaves to
    the shield's own path only readings that are not finite or so large that an intermediate
    could overflow, never ordinary ones."""
    shield = _SHIELDS[name]()
    if near:
        pair[2] = [pair[0][k] + 0.03 * pair[2][k] for k in range(3)]
    ok, value, threshold = _decide_compiled(shield, pair)
    d = shield.decide(*pair)
    if ok:
        assert np.array_equal([value, threshold], [d.value, d.threshold], equal_nan=True)
        if shield.enforcing:
            assert d.stop == (not value - threshold > 0.0)
    else:
        assert shield.enforcing
        flat = [abs(x) for row in pair for x in row]
        assert not all(math.isfinite(x) and x < 1e100 for x in flat), (pair, d)


def test_the_compiled_pair_decision_by_hand():
    """TTC: the hand 0.3 m ahead of the TCP, closing at 0.5 m/s, radii 0.05 + 0.05: contact
    when the gap of 0.2 m is closed, after 0.4 s, below tt_stop = 0.5 s (a stop). ISO, the
    same scene: distance 0.2 m against S = (v_h + v_r) T_b = 0.5 m/s x 0.5 s = 0.25 m (a
    stop); the hand still: S = 0.125 m, clear."""
    pair = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0]]
    ok, value, threshold = _decide_compiled(make_shield("ttc"), pair)
    assert ok and value == pytest.approx(0.4) and threshold == 0.5
    ok, value, threshold = _decide_compiled(make_shield("iso"), pair)
    assert ok and value == pytest.approx(0.2) and threshold == pytest.approx(0.25)
    pair[1] = [0.25, 0.0, 0.0]
    ok, value, threshold = _decide_compiled(make_shield("iso"), pair)
    assert ok and threshold == pytest.approx(0.125) and value - threshold > 0


@settings(max_examples=200, deadline=None)
@given(
    steps=st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=40),
    automatic=st.booleans(),
)
def test_the_compiled_monitor_is_algorithm_1_of_the_safety_monitor(steps, automatic):
    """Random decisions (stop or clear) and resume commands: the kernel's latch, pending
    command and event follow SafetyMonitor.advance's, tick for tick, in both resume modes."""
    from ttc_gym.safety import MonitorEvent, SafetyMonitor

    mon = SafetyMonitor("ttc", resume="automatic" if automatic else "command")
    events = list(MonitorEvent)
    stopped, pending = False, False
    for stop, resume in steps:
        if resume:
            mon.request_resume()
            pending = stopped
        decision = mon.shield.decide([0, 0, 0], [0, 0, 0], [0.0 if stop else 1.0, 0, 0], [0, 0, 0])
        assert decision.stop == stop
        out = mon.advance(decision)
        stopped, pending, event = compiled_tick.monitor_advance(stopped, pending, automatic, stop)
        assert (stopped, pending) == (mon.stopped, mon._resume_pending)
        assert events[event] is out.event


def _ticks(cell, n, hand, hand_v):
    return [cell.tick(hand, hand_v) for _ in range(n)]


def _twin_cells(shield_name, monkeypatch, sphere_set="effector"):
    from ttc_gym.sim.tick import SimConfig

    cells = []
    for compiled in (True, False):
        monkeypatch.setenv(compiled_tick.ENV_VAR, "1" if compiled else "0")
        c = Cell(shield_name, sim=SimConfig(sphere_set=sphere_set))
        c.move_to([0.5, 0.1, 0.25])
        cells.append(c)
    return cells


def _equal(f, g) -> bool:
    """Equal to the bit, NaN equal to NaN, field by field."""
    if isinstance(f, np.ndarray):
        return np.array_equal(f, g, equal_nan=True)
    if isinstance(f, tuple):
        return len(f) == len(g) and all(_equal(a, b) for a, b in zip(f, g, strict=True))
    if isinstance(f, float):
        return f == g or (f != f and g != g)
    return f == g


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert _equal(x, y), (x, y)


def test_the_compiled_tick_follows_a_shield_changed_between_ticks(monkeypatch):
    """A shield is a plain object: its tt_stop changed, or the monitor's shield replaced, or
    the monitor replaced by one that resumes by itself, the next tick decides by it (the
    whole tick bound again), as the Python tick does."""
    from ttc_gym.safety import SafetyMonitor

    fast, slow = _twin_cells("ttc", monkeypatch)
    runs = []
    for c in (fast, slow):
        # 0.37 m above the TCP, closing at 0.3 m/s: contact in about 0.9 s
        hand, v = [0.577, 0.0, 0.8], [0.0, 0.0, -0.3]
        ticks = _ticks(c, 5, hand, v)
        c.shield.ttstop_s = 3.0  # a long horizon: the approaching hand stops the robot
        ticks += _ticks(c, 5, hand, v)
        c.monitor.shield = make_shield("iso", speed_mode="magnitude")
        c.request_resume()
        ticks += _ticks(c, 5, [0.9, 0.3, 0.3], [0.0, 0.0, 0.0])
        c.monitor = SafetyMonitor("ttc", c.monitor.nominal_speed_mps, resume="automatic")
        ticks += _ticks(c, 3, hand, [0.0, 0.0, -3.0]) + _ticks(c, 5, [0.9, 0.3, 0.3], [0, 0, 0])
        runs.append(ticks)
        assert c.shield.name == "ttc"
    assert fast._whole is not None and slow._whole is None
    _same(*runs)
    thresholds = [t.decision.threshold for t in runs[0]]
    assert thresholds[4] == 0.5 and thresholds[5] == 3.0
    events = [t.event.value for t in runs[0]]
    assert "stop_issued" in events[5:10] and "resumed" in events[10:15]
    assert events[15:].count("stop_issued") == 1 and events[15:].count("resumed") == 1


def test_a_fuzzy_system_without_flat_arrays_is_decided_by_the_shield_in_python(monkeypatch):
    """A system of more than six output terms has no arrays of its single path: the cell
    keeps its two compiled halves around the shield's own decision, the same ticks."""
    from tests.sim.test_compiled_sets import eight_output_terms

    fuzzy = eight_output_terms()
    assert compiled_tick.shield_args(make_shield("fuzzy_iso", fuzzy=fuzzy)) is None
    fast, slow = _twin_cells("ttc", monkeypatch)
    runs = []
    for c in (fast, slow):
        c.monitor.shield = make_shield("fuzzy_iso", fuzzy=fuzzy)
        runs.append(_ticks(c, 12, [0.62, 0.12, 0.22], [-0.3, 0.0, 0.0]))
    assert fast._whole is None
    _same(*runs)


@pytest.mark.parametrize("sphere_set", ["effector", "whole_body"])
def test_readings_the_compiled_tick_leaves_to_the_shield_tick_as_the_python_tick(
    sphere_set, monkeypatch
):
    """A hand that is not finite (the tick only begun: the shield's own path decides), and a
    finite hand whose velocity is not (on the whole body the kernel has made the sets, and
    the shield decides on them), between ordinary ticks: the same ticks as the Python tick's,
    the robot stopped, a resume refused, then one accepted."""
    from ttc_gym.sim.sensing import WholeBodySensing

    fast, slow = _twin_cells("iso", monkeypatch, sphere_set)
    on_sets = []
    own = WholeBodySensing.decide_on_sets
    monkeypatch.setattr(WholeBodySensing, "decide_on_sets", lambda *a: on_sets.append(1) or own(*a))
    runs = []
    for c in (fast, slow):
        ticks = _ticks(c, 4, [0.9, 0.3, 0.3], [0.0, 0.0, 0.0])
        ticks += _ticks(c, 2, [math.nan, 0.3, 0.3], [0.0, 0.0, 0.0])
        c.request_resume()
        ticks += _ticks(c, 2, [0.9, 0.3, 0.3], [math.inf, 0.0, 0.0])
        c.request_resume()
        ticks += _ticks(c, 4, [0.9, 0.3, 0.3], [0.0, 0.0, 0.0])
        runs.append(ticks)
        if c is fast:  # the compiled tick left the shield the sets of the two bad velocities
            assert len(on_sets) == (2 if sphere_set == "whole_body" else 0)
    assert fast._whole is not None
    _same(*runs)
    reasons = [t.decision.reason for t in runs[0]]
    assert reasons[4:8] == ["invalid_input"] * 4 and reasons[8:] == ["clear"] * 4
    assert [t.stopped for t in runs[0]] == [False] * 4 + [True] * 4 + [False] * 4
    events = [t.event.value for t in runs[0]]
    assert events[4] == "stop_issued" and events[6] == "resume_refused" and events[8] == "resumed"
