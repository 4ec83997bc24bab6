"""startle_stress end to end on a tiny setting (its numbers belong to its own run), its counts
against the episode's, and its one-line errors."""

import json

import pytest
from ttc_gym.benchmarks import startle_stress
from ttc_gym.benchmarks.suite.units import WorkUnit


def test_a_stressed_episode_startles_on_every_approach_and_counts_against_the_env():
    # no shield: the robot keeps going at the person, whom its approaches startle
    row = startle_stress.run_stressed(WorkUnit("none", "coworker", "high", "nearest", 2, 20.0))
    assert row["startles"] >= 1
    assert 0 <= row["contacts_after_startle"] <= row["contacts_moving"]
    c = row["closest_after_startle"]
    assert c is not None and 0 <= c["since_startle_s"] <= startle_stress.AFTER_STARTLE_S
    assert c["separation"][c["t"].index(0.0)] == pytest.approx(c["separation_m"], abs=1e-4)
    assert c["separation_m"] >= row["min_separation_moving_m"] - 1e-4  # the episode's minimum


def test_it_writes_json_table_and_figure(tmp_path):
    doc = startle_stress.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "8", "--shields", "ttc,none",
         "--out", str(tmp_path)]
    )  # fmt: skip
    data = json.loads((tmp_path / "startle_stress.json").read_text())
    assert list(data["shields"]) == ["ttc", "none"] == list(doc["shields"])
    assert data["human_params"] == {"startle_probability": 1.0}
    assert "| ttc |" in (tmp_path / "startle_stress.md").read_text()
    assert (tmp_path / "startle_stress.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--shields", "ttc,fast"], "--shields must be a comma-separated list of"),
        (["--interaction", "extreme"], "--interaction must be one of"),
        (["--episodes", "0"], "--episodes must be >= 1"),
        (["--max-episode-s", "-1"], "--max-episode-s must be"),
    ],
)
def test_bad_arguments_fail_in_one_line_and_write_nothing(tmp_path, capsys, args, match):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        startle_stress.main([*args, "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
    assert not out.exists()
