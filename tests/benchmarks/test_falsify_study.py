"""The study behind docs/results/falsify.md: one folder per case, one table per start bound,
the cell's verdict per row, and a rerun that reports the finished cases again unchanged."""

import pytest
from ttc_gym.benchmarks import falsify_study

SMALL_CASES = {(0.5, 0.1): (("none", ()), ("iso", (("intrusion_m", 0.5),)))}


def test_one_table_per_bound_one_row_per_case_and_a_rerun_is_the_same(tmp_path, monkeypatch):
    monkeypatch.setattr(falsify_study, "CASES", SMALL_CASES)
    out = tmp_path / "study"
    args = ["--budget", "80", "--workers", "1", "--no-progress", "--out", str(out)]
    assert falsify_study.main(args) == 0
    text = (out / "falsify_study.md").read_text()
    assert "## A hand that starts at least 0.5 m from the robot" in text
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert [r.split(" | ")[0] for r in rows] == ["| `none`", "| `iso`, intrusion_m = 0.5"]
    assert (out / "gap0.5_table0.1" / "iso_intrusion_m_0.5" / "falsify.json").exists()
    # no shield: the search finds contacts, and the cell plays the fastest one
    none = rows[0].split(" | ")
    assert int(none[3]) > 0 and none[-1].rstrip(" |") != "-"
    log = (out / "gap0.5_table0.1" / "none" / "units.jsonl").read_text()
    assert falsify_study.main(args) == 0
    assert (out / "falsify_study.md").read_text() == text
    assert (out / "gap0.5_table0.1" / "none" / "units.jsonl").read_text() == log


@pytest.mark.parametrize(
    ("args", "needle"),
    [(["--budget", "10"], "--budget must be at least 80"), (["--workers", "0"], "--workers")],
)
def test_bad_arguments_are_one_line(tmp_path, capsys, args, needle):
    with pytest.raises(SystemExit) as exit_:
        falsify_study.main([*args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and needle in err
    assert not (tmp_path / "o").exists()
