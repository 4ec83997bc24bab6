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


def test_both_sets_report_the_whole_body_ratio(capsys):
    results = perf_cell.main(["--ticks", "10", "--repeat", "1"])
    for shield in ("ttc", "iso", "fuzzy_iso"):
        whole, effector = results[f"{shield}/whole_body"], results[f"{shield}/effector"]
        assert whole["vs_effector"] == whole["tick_s"] / effector["tick_s"]
    assert "whole-body tick / effector tick" in capsys.readouterr().out
