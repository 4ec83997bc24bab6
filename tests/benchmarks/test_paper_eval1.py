"""paper_eval1 end to end on a few runs: schema, files, determinism, bad arguments."""

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from ttc_gym.benchmarks import paper_eval1

SCHEMA = json.loads((Path(__file__).parents[2] / "benchmarks/schemas/paper_eval1.json").read_text())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval1")
    report = paper_eval1.main(
        ["--runs", "40", "--seed", "3", "--out", str(out), "--loop-runs", "2"]
    )
    return out, report


def test_writes_schema_valid_json_table_and_figures(smoke):
    out, _ = smoke
    data = json.loads((out / "paper_eval1.json").read_text())
    jsonschema.validate(data, SCHEMA)
    assert data["config"]["runs"] == 40 and data["config"]["speed_mode"] == "magnitude"
    for key in "ACE":
        for m in ("ttc", "iso", "fuzzy_iso"):
            assert data["cases"][key]["methods"][m]["n"] == 40
            assert data["cases"][key]["methods"][m]["collisions"] == 0
    table = (out / "paper_eval1.md").read_text()
    assert "| E | % more time moving | iso |" in table and "802.68" in table
    assert "## Beyond the chapter: the speed-scaling shields on the same runs" in table
    assert "| C | ttc_scaled |" in table
    for name in (
        "fig1_3_human_path.png",
        "fig1_4_time_moving.png",
        "fig1_6_final_distance.png",
        "fig_eval1_scaled.png",
    ):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))  # no half-written leftovers


def test_schema_rejects_a_missing_key(smoke):
    _, report = smoke
    broken = json.loads(json.dumps(report))
    del broken["cases"]["C"]["dunn_sidak"]["time_moving"]["ttc-iso"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, SCHEMA)


def test_same_seed_same_numbers(smoke, tmp_path):
    _, report = smoke
    again = paper_eval1.main(
        ["--runs", "40", "--seed", "3", "--out", str(tmp_path), "--loop-runs", "1", "--no-figures"]
    )
    assert again["cases"] == report["cases"]


def test_the_scaled_shields_run_on_the_same_runs_and_never_collide(smoke):
    _, report = smoke
    for key in "ACE":
        table = report["speed_scaling"][key]
        assert set(table) == {
            "ttc",
            "iso",
            "fuzzy_iso",
            "ttc_scaled",
            "iso_scaled",
            "fuzzy_iso_scaled",
        }
        for m, row in table.items():
            assert row["n"] == 40 and row["collisions"] == 0, (key, m)
            # the stop-only rows are the chapter's table's, from the same runs
            if m in report["cases"][key]["methods"]:
                chapter = report["cases"][key]["methods"][m]
                assert row["time_moving_mean_s"] == chapter["time_moving_mean_s"]
        # slowing instead of stopping: the ISO robot's path before its stop is longer
        assert table["iso_scaled"]["travelled_mean_m"] > table["iso"]["travelled_mean_m"]


def test_ttc_moves_longer_than_iso_in_c_and_e(smoke):
    _, report = smoke
    for key in "CE":
        methods = report["cases"][key]["methods"]
        assert methods["ttc"]["time_moving_mean_s"] > methods["fuzzy_iso"]["time_moving_mean_s"]
        assert methods["fuzzy_iso"]["time_moving_mean_s"] > methods["iso"]["time_moving_mean_s"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--runs", "1"], "--runs must be >= 2"),
        (["--speed-mode", "fast"], "invalid choice"),
        (["--noise-dbw", "nan"], "noise_dbw must be finite"),
    ],
)
def test_bad_arguments_exit_2_without_output(tmp_path, args, message):
    out = tmp_path / "never"
    proc = subprocess.run(
        [sys.executable, "-m", "ttc_gym.benchmarks.paper_eval1", "--out", str(out), *args],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and message in proc.stderr
    assert not out.exists()
