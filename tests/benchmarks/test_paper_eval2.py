"""paper_eval2 end to end: schema, files, the chapter's ordering, determinism, errors."""

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from ttc_gym.benchmarks import paper_eval2

from ttc_gym.humans import linear_hand
from ttc_gym.sim.cell import Cell
from ttc_gym.sim.scene import CellConfig
from ttc_gym.sim.two_spheres import TwoSphereConfig, make_method_shields

ROOT = Path(__file__).parents[2]
SCHEMA = json.loads((ROOT / "benchmarks/schemas/paper_eval2.json").read_text())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval2")
    return out, paper_eval2.main(["--out", str(out), "--seed", "1"])


def test_writes_schema_valid_json_table_and_figure(smoke):
    out, doc = smoke
    data = json.loads((out / "paper_eval2.json").read_text())
    jsonschema.validate(data, SCHEMA)
    assert data == json.loads(json.dumps(doc))
    assert set(data) == {"config", "cases"}
    np.testing.assert_allclose(data["cases"]["A"]["human_speeds_mps"], [0.3, 0.4, 0.5, 0.6])
    np.testing.assert_allclose(data["cases"]["C"]["human_speeds_mps"], [0.0, 0.05, 0.1, 0.15])
    assert "23.22 %" in (out / "paper_eval2.md").read_text()
    assert (out / "fig1_7_distance_to_target.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))


def test_schema_rejects_a_fifth_speed_and_an_extra_key(smoke):
    _, doc = smoke
    broken = json.loads(json.dumps(doc))
    broken["cases"]["E"]["human_speeds_mps"].append(0.7)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, SCHEMA)
    broken = json.loads(json.dumps(doc))
    broken["cases"]["A"]["methods"]["ttc"]["extra"] = 1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, SCHEMA)


def test_ttc_gets_closer_to_the_target_in_c_and_e_without_collisions(smoke):
    _, doc = smoke
    for key in "CE":
        assert paper_eval2.shorter_pct(doc, key, "iso") > 10.0
        assert paper_eval2.shorter_pct(doc, key, "fuzzy_iso") > 10.0
    assert abs(paper_eval2.shorter_pct(doc, "A", "iso")) < 10.0  # case A: the methods agree
    for case in doc["cases"].values():
        assert all(m["collisions"] == 0 for m in case["methods"].values())


def test_a_run_is_deterministic_and_stops_on_the_hand():
    cfg, cell_cfg = TwoSphereConfig(), CellConfig()
    start, target, hand_start, hand_dir = paper_eval2.case_geometry("A", cfg, cell_cfg)
    # case A: the hand starts 0.9 m between surfaces ahead, on the segment's line, coming back
    u = (target - start) / np.linalg.norm(target - start)
    np.testing.assert_allclose(hand_start - start, 1.0 * u)
    np.testing.assert_allclose(hand_dir, -u)
    cell = Cell(make_method_shields(cfg)["ttc"], cell=cell_cfg)
    q = cell.settle_at(start)
    runs = []
    for _ in range(2):
        hand = linear_hand(hand_start, 0.4 * hand_dir, 300, 0.01, 0.1, np.random.default_rng(2))
        runs.append(paper_eval2.run_one(cell, q, target, hand, 3.0))
    assert runs[0].stopped and runs[0].time_moving_s < 3.0
    np.testing.assert_array_equal(runs[0].distance_to_target_m, runs[1].distance_to_target_m)
    d = runs[0].distance_to_target_m
    assert d[0] == pytest.approx(np.linalg.norm(target - start), abs=1e-3)
    assert np.ptp(d[-50:]) < 1e-3  # at rest after the stop


def test_cli_refuses_a_file_as_output_folder_and_writes_nothing(tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "ttc_gym.benchmarks.paper_eval2",
            "--out",
            str(target),
            "--no-figures",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "--out" in proc.stderr
    assert target.read_text() == "not a folder"
