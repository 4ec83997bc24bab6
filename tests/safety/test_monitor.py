"""Algorithm 1: the latching stop, explicit resume, events, and batch = many singles."""

import numpy as np
import pytest

from ttc_gym.safety import BatchSafetyMonitor, MonitorEvent, SafetyMonitor, TTCShield

FAR = ((0, 0, 0), (0.2, 0, 0), (2.0, 0, 0), (0, 0, 0))  # TTC 9.5 s
NEAR = ((0, 0, 0), (0.2, 0, 0), (0.3, 0, 0), (-0.3, 0, 0))  # TTC 0.4 s <= 0.5 s
AWAY = ((0, 0, 0), (0.0, 0, 0), (0.3, 0, 0), (0.3, 0, 0))  # human withdrawing: clear


def test_stop_latches_until_resume_and_resume_checks_the_shield():
    m = SafetyMonitor("ttc", nominal_speed_mps=0.2)
    out = m.step(*FAR)
    assert (out.speed_mps, out.stopped, out.event) == (0.2, False, MonitorEvent.NONE)
    out = m.step(*NEAR)
    assert (out.speed_mps, out.stopped, out.event) == (0.0, True, MonitorEvent.STOP_ISSUED)
    assert m.n_stops == 1
    # the danger passes, but Algorithm 1 has left its loop: stopped until the human says so
    for _ in range(5):
        out = m.step(*AWAY)
        assert out.stopped and out.speed_mps == 0.0 and out.event == MonitorEvent.NONE
        assert not out.decision.stop
    # a resume while the shield still fires is refused and spent
    m.step(*NEAR)
    m.request_resume()
    out = m.step(*NEAR)
    assert out.stopped and out.event == MonitorEvent.RESUME_REFUSED
    out = m.step(*AWAY)
    assert out.stopped and out.event == MonitorEvent.NONE
    # a resume while clear is accepted at the next tick
    m.request_resume()
    out = m.step(*AWAY)
    assert (out.speed_mps, out.stopped, out.event) == (0.2, False, MonitorEvent.RESUMED)
    assert m.step(*NEAR).event == MonitorEvent.STOP_ISSUED and m.n_stops == 2


def test_resume_while_moving_is_ignored_and_reset_clears():
    m = SafetyMonitor(TTCShield(ttstop_s=0.5))
    m.request_resume()
    m.step(*NEAR)
    assert m.stopped and m.step(*AWAY).stopped  # the early resume did not carry over
    m.reset()
    assert not m.stopped and m.n_stops == 0


def test_invalid_data_issues_a_stop():
    m = SafetyMonitor("iso")
    out = m.step((0, 0, float("nan")), (0, 0, 0), (1, 0, 0), (0, 0, 0))
    assert out.stopped and out.decision.reason == "invalid_input"


def test_parameters_validated():
    with pytest.raises(ValueError, match="nominal_speed_mps must be a finite number > 0, got 0"):
        SafetyMonitor("ttc", nominal_speed_mps=0)
    with pytest.raises(ValueError, match="shield must be one of"):
        SafetyMonitor("ttx")
    with pytest.raises(ValueError, match="given with a built shield"):
        SafetyMonitor(TTCShield(), ttstop_s=0.3)
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        BatchSafetyMonitor("ttc", n=0)


@pytest.mark.parametrize("shield", ["ttc", "iso", "fuzzy_iso"])
def test_batch_monitor_equals_independent_single_monitors(shield):
    rng = np.random.default_rng(2)
    n, ticks = 16, 60
    batch = BatchSafetyMonitor(shield, n=n)
    singles = [SafetyMonitor(shield) for _ in range(n)]
    for _ in range(ticks):
        p_r, v_r = rng.uniform(-0.3, 0.3, (n, 3)), rng.normal(0, 0.3, (n, 3))
        p_h, v_h = rng.uniform(-0.3, 0.3, (n, 3)), rng.normal(0, 0.3, (n, 3))
        resume = rng.random(n) < 0.2
        batch.request_resume(resume)
        for i in np.flatnonzero(resume):
            singles[i].request_resume()
        out = batch.step(p_r, v_r, p_h, v_h)
        ref = [m.step(p_r[i], v_r[i], p_h[i], v_h[i]) for i, m in enumerate(singles)]
        np.testing.assert_array_equal(out.stopped, [r.stopped for r in ref])
        np.testing.assert_array_equal(out.speed_mps, [r.speed_mps for r in ref])
        np.testing.assert_array_equal(
            out.stop_issued, [r.event == MonitorEvent.STOP_ISSUED for r in ref]
        )
        np.testing.assert_array_equal(out.resumed, [r.event == MonitorEvent.RESUMED for r in ref])
    np.testing.assert_array_equal(batch.n_stops, [m.n_stops for m in singles])
    assert batch.n_stops.sum() > n  # the random walk exercised stops and resumes
