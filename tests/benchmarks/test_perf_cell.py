"""perf_cell runs and reports a ratio for each shield (the speed itself is not asserted
here: timings belong to the benchmark's own run, not to CI)."""

from ttc_gym.benchmarks import perf_cell


def test_reports_step_tick_and_ratio(capsys):
    results = perf_cell.main(["--ticks", "20", "--repeat", "1", "--sphere-set", "effector"])
    assert set(results) == {"ttc/effector", "iso/effector", "fuzzy_iso/effector"}
    for r in results.values():
        assert r["step_s"] > 0 and r["tick_s"] > 0
        assert r["ratio"] == r["tick_s"] / (5 * r["step_s"])
    assert "tick / raw substeps" in capsys.readouterr().out
