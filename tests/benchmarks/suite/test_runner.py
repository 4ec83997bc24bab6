"""The runner: the same rows on every backend, retry once, report what failed twice, survive a
dead worker, stop on Ctrl-C with what finished already handed over."""

import functools
import os
import signal
from pathlib import Path

import pytest
from ttc_gym.benchmarks.suite import runner
from ttc_gym.benchmarks.suite.units import WorkUnit, run_unit

UNITS = [
    WorkUnit(s, "coworker", "high", "nearest", seed, 6.0)
    for seed in (0, 1)
    for s in ("ttc", "none")
]


def fake(unit: WorkUnit) -> dict:
    return {"unit": unit.key, "value": unit.seed * 10 + len(unit.shield)}


def flaky(marks: str, mode: str, unit: WorkUnit) -> dict:
    """Fails (raises, or kills its process) on the first attempt at seed 1, or always."""
    mark = Path(marks) / unit.key.replace("/", "_")
    if unit.seed == 1 and (mode.startswith("always") or not mark.exists()):
        mark.touch()
        if mode.endswith("crash"):
            os._exit(3)
        raise RuntimeError(f"boom at {unit.key}\nsecond line")
    return fake(unit)


def _collect(units, **kw):
    rows = {}
    rep = runner.run_units(units, lambda u, r: rows.__setitem__(u.key, r), **kw)
    return rows, rep


def test_serial_and_pool_give_the_same_rows_of_real_episodes():
    serial, rep1 = _collect(UNITS, workers=1)
    pooled, rep2 = _collect(UNITS, workers=2)
    assert serial == pooled and len(serial) == len(UNITS)
    assert serial[UNITS[0].key] == run_unit(UNITS[0])
    assert rep1.done == rep2.done == len(UNITS) and not rep1.failures


@pytest.mark.parametrize(("workers", "mode"), [(1, "once"), (2, "once"), (2, "once-crash")])
def test_a_failed_unit_is_retried_once(tmp_path, workers, mode):
    fn = functools.partial(flaky, str(tmp_path), mode)
    rows, rep = _collect(UNITS, workers=workers, fn=fn)
    assert rows == {u.key: fake(u) for u in UNITS}
    assert not rep.failures and rep.retried >= 2  # both seed-1 units (a crash may take more)


@pytest.mark.parametrize(("workers", "mode"), [(1, "always"), (2, "always")])
def test_a_unit_that_fails_twice_is_reported_not_dropped(tmp_path, workers, mode):
    seen = []
    fn = functools.partial(flaky, str(tmp_path), mode)
    rows, rep = _collect(UNITS, workers=workers, fn=fn, on_failure=seen.append)
    failed = {f.unit for f in rep.failures}
    assert failed == {u for u in UNITS if u.seed == 1} and seen == rep.failures
    assert all(f.attempts == 2 and f.error.startswith("RuntimeError: boom") for f in rep.failures)
    assert "\n" not in rep.failures[0].error
    assert set(rows) == {u.key for u in UNITS if u.seed == 0}
    assert rep.done + len(rep.failures) == len(UNITS)


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_with_the_finished_rows_handed_over(workers):
    rows = []

    def on_row(unit, row):
        rows.append(row)
        if len(rows) == 2:
            raise KeyboardInterrupt

    before = signal.getsignal(signal.SIGINT)
    rep = runner.run_units(UNITS * 3, on_row, workers=workers, fn=fake)
    assert rep.interrupted and rep.done == 1 and len(rows) == 2
    # the cleanup ignored further Ctrl-Cs, and gave the process its handler back afterwards
    assert signal.getsignal(signal.SIGINT) is before


def test_an_interrupted_pool_leaves_no_process_and_no_executor_thread():
    """After an interrupted run's cleanup, no worker process and no executor's management
    thread is left (one still tearing down when the interpreter exits can race its exit)."""
    import threading

    before = set(threading.enumerate())
    pool = runner._Pool(fake, 2)
    for unit in UNITS * 2:
        pool.submit(unit)
    processes = list(pool.pool._processes.values())
    assert processes and any(t not in before for t in threading.enumerate())
    pool.close(cancel=True)
    assert not [p for p in processes if p.is_alive()]
    assert [t for t in threading.enumerate() if t not in before and t.is_alive()] == []


def test_bad_workers_and_ray_addresses():
    with pytest.raises(ValueError, match="workers must be >= 1, got 0"):
        runner.run_units(UNITS, lambda u, r: None, workers=0)
    with pytest.raises(ValueError, match="'auto' or HOST:PORT"):
        runner.check_ray_address("nowhere")
    with pytest.raises(ConnectionError, match=r"no Ray cluster answers at 127\.0\.0\.1:1"):
        runner.check_ray_address("127.0.0.1:1")
    assert runner.default_workers() >= 1


def test_a_unit_whose_worker_always_dies_is_reported_after_two_runs_alone(tmp_path):
    fn = functools.partial(flaky, str(tmp_path), "always-crash")
    rows, rep = _collect(UNITS, workers=2, fn=fn)
    assert {f.unit for f in rep.failures} == {u for u in UNITS if u.seed == 1}
    assert all(f.attempts == 2 and f.error.startswith("worker process died") for f in rep.failures)
    assert set(rows) == {u.key for u in UNITS if u.seed == 0}  # the others lose nothing
