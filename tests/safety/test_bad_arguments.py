"""Bad arguments to the safety core: each error names the parameter, the value and what is
allowed (regressions of a round of hostile input); shields, systems and monitors pickle."""

import pickle
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
import pytest

from ttc_gym.safety import (
    DEFAULT_FUZZY_ISO,
    SHIELD_NAMES,
    BatchSafetyMonitor,
    SafetyMonitor,
    Trapezoid,
    fuzzy_iso_system,
    make_shield,
    protective_distance,
    time_to_contact,
)

Z = (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: make_shield("ttc").decide(None, Z, Z, Z), r"p_r must be 3 numbers .*got None"),
        (lambda: make_shield("iso").decide("abc", Z, Z, Z), r"p_r must be 3 numbers .*'abc'"),
        (lambda: make_shield("ttc").decide(Z, Z, ("a", 0, 0), Z), r"p_h must be 3 numbers"),
        (lambda: make_shield("none").decide(Z, [None, 0, 0], Z, Z), r"v_r must be 3 numbers"),
        (lambda: make_shield("ttc").decide_batch(Z, Z, Z, "xyz"), r"v_h must be numbers"),
        (lambda: time_to_contact(Z, Z, Z, Z, r_r="a", r_h=0.05), r"r_r must be finite numbers"),
        (
            lambda: time_to_contact(Z, Z, Z, Z, r_r=0.05, r_h=None),
            r"r_h must be finite and > 0 everywhere, got nan",
        ),
        (lambda: BatchSafetyMonitor(n="abc"), r"n must be an integer >= 1, got 'abc'"),
        (lambda: BatchSafetyMonitor(n=2.0), r"n must be an integer >= 1, got 2\.0"),
        (lambda: SafetyMonitor(nominal_speed_mps="0.2"), r"nominal_speed_mps must be a finite"),
        (lambda: fuzzy_iso_system(d_dot_scale_mps="x"), r"d_dot_scale_mps must be a finite"),
        (lambda: Trapezoid("a", 0, 1, 2), r"a must be a number .*got 'a'"),
        (lambda: Trapezoid(0, 1, None, 2), r"c must be a number .*got None"),
        (
            lambda: protective_distance(
                0.2, 0.3, reaction_time_s=0.1, stopping_time_s=0.3, stopping_speed_mps=-5
            ),
            r"stopping_speed_mps must be finite and >= 0 everywhere, got -5",
        ),
        (
            lambda: make_shield("iso", surface_distance="no"),
            r"surface_distance must be True or False, got 'no'",
        ),
        (lambda: make_shield("ttc", ttstop_s="0.5"), r"ttstop_s must be a finite number > 0"),
    ],
)
def test_errors_name_the_argument_and_what_is_allowed(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_batch_monitor_rejects_repeated_and_negative_run_indices():
    monitor = BatchSafetyMonitor("ttc", n=3)
    near = np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"active repeats a run index: \[0 0\]"):
        monitor.step(near, near, near, near, active=[0, 0])
    with pytest.raises(ValueError, match=r"active holds indices outside \[0, 3\): \[-1\]"):
        monitor.step(near[:1], near[:1], near[:1], near[:1], active=[-1])
    with pytest.raises(ValueError, match="active must be a 1-D sequence of run indices"):
        monitor.step(near, near, near, near, active=[True, False])
    with pytest.raises(ValueError, match=r"which holds indices outside \[0, 3\)"):
        monitor.request_resume([3])
    assert monitor.n_stops.tolist() == [0, 0, 0]  # nothing was counted by the refused ticks
    out = monitor.step(near, near, near, near, active=[2, 0])  # touching: both stop, once each
    assert out.stop_issued.tolist() == [True, True] and monitor.n_stops.tolist() == [1, 0, 1]


def _decide(shield):
    return shield.decide((0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.5, 0.0, 0.0), (-0.2, 0.0, 0.0))


@pytest.mark.parametrize("name", SHIELD_NAMES)
def test_every_shield_and_monitor_pickles_and_decides_the_same(name):
    shield = make_shield(name)
    assert _decide(pickle.loads(pickle.dumps(shield))) == _decide(shield)
    args = ((0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.5, 0.0, 0.0), (-0.2, 0.0, 0.0))
    monitor = pickle.loads(pickle.dumps(SafetyMonitor(shield)))
    assert monitor.step(*args) == SafetyMonitor(shield).step(*args)
    batch = pickle.loads(pickle.dumps(BatchSafetyMonitor(shield, n=2)))
    assert batch.n == 2


def test_the_fuzzy_system_pickles_with_its_compiled_rules():
    system = pickle.loads(pickle.dumps(DEFAULT_FUZZY_ISO))
    x = np.linspace(-1.0, 1.0, 7)
    assert np.array_equal(system.evaluate(x, x[::-1]), DEFAULT_FUZZY_ISO.evaluate(x, x[::-1]))
    assert system.evaluate_one(-0.3, 0.02) == DEFAULT_FUZZY_ISO.evaluate_one(-0.3, 0.02)


def test_a_fuzzy_iso_shield_crosses_a_spawn_process_pool():
    shield = make_shield("fuzzy_iso")
    with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool:
        assert pool.submit(_decide, shield).result(timeout=120) == _decide(shield)
