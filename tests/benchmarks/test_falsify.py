"""``ttc-gym falsify``: its files, the same numbers for the same seed and for any number of
workers or Ray, resuming after an interruption, the search's power on an unshielded robot, the
cell's confirmation, and one-line errors before anything is written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ttc_gym.benchmarks import falsify, falsify_search
from ttc_gym.benchmarks.falsify_search import FalsifyRun

SMALL = ["--budget", "160", "--popsize", "8", "--no-progress", "--workers", "1"]
ROOT = Path(__file__).parents[2]


def _same(a: dict, b: dict) -> bool:
    """Two falsify.json documents alike but for the wall time and the backend."""
    drop = ("wall_s", "backend")
    return {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop
    }


def test_writes_its_files_and_repeats_under_a_seed(tmp_path, capsys):
    out = tmp_path / "f"
    assert falsify.main(["--shield", "ttc", *SMALL, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "falsify.json").read_text())
    assert doc["shield"] == "ttc" and doc["evaluations"] == 160
    assert doc["random_baseline"]["evaluations"] == 160
    worst = doc["worst"]
    assert set(worst) == {"min_separation_moving_m", "contact_speed_mps", "params"}
    assert set(worst["params"]) == set(falsify.HandMotionSpace.names)
    assert (out / "falsify.md").read_text() == printed and "| CMA-ES |" in printed
    assert (out / "falsify.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["config"]["cma"] and doc["backend"] == "local pool, 1 workers"
    # the cell played the worst cases, each against the simulator's numbers
    cell = doc["cell_confirmation"]
    assert set(cell["cases"]) <= {"worst", "fastest_contact", "random_worst"}
    assert "worst" in cell["cases"] and "| worst |" in printed
    for name, case in cell["cases"].items():
        sim = doc["random_baseline"]["worst"] if name == "random_worst" else doc[name]
        assert case["simulator"]["min_separation_moving_m"] == sim["min_separation_moving_m"]
        contact_both = (case["contact_speed_mps"] > 0) == (sim["contact_speed_mps"] > 0)
        assert case["confirmed"] == contact_both
        assert case["body_min_separation_moving_m"] <= case["min_separation_moving_m"] + 1e-12
    # the same seed, two workers: the same numbers
    again = tmp_path / "g"
    args = ["--shield", "ttc", *SMALL[:-2], "--workers", "2", "--out", str(again)]
    assert falsify.main(args) == 0
    second = json.loads((again / "falsify.json").read_text())
    assert second["backend"] == "local pool, 2 workers" and _same(second, doc)
    # the worst case reported is what the simulator gives for its parameters, in a space with
    # the run's start bound and table (the cube's coordinates depend on both)
    assert doc["config"]["table_below_m"] == 0.10
    shield, space, cfg = FalsifyRun("ttc").make()
    x = space.encode(worst["params"])[None, :]
    again_out = falsify_search.evaluate(shield, space, x, cfg)
    assert again_out["min_sep"][0] == pytest.approx(worst["min_separation_moving_m"], abs=1e-9)


def test_the_search_finds_contacts_with_no_shield_and_gets_closer_than_random():
    run = FalsifyRun("none", budget=400, popsize=10, seed=1, min_start_gap_m=0.3)
    searched, sampled = falsify_search.run_here(run)
    assert searched.n == sampled.n == 400
    assert searched.contacts > 0 and searched.speed == pytest.approx(0.2)
    assert searched.contacts > sampled.contacts  # it finds the contacts, then stays there
    assert np.isfinite(searched.sep) and searched.sep < 0.0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--shield", "laser"], "unknown shield 'laser': --shield takes"),
        (["--shield", "ttc", "--shield-param", "ttstop_s"], "--shield-param takes NAME=V"),
        (["--shield", "ttc", "--shield-param", "ttstop_s=-1"], "ttstop_s must be a finite"),
        (["--shield", "ttc", "--shield-param", "reaction_time_s=1"], "invalid parameter"),
        (["--shield", "ttc", "--budget", "10"], "--budget must be at least 2 x --popsize"),
        (["--shield", "ttc", "--popsize", "2", "--budget", "10"], "--popsize must be >= 4"),
        (["--shield", "ttc", "--min-start-gap-m", "2"], "--min-start-gap-m must be in"),
        (["--shield", "ttc", "--sensor-latency-s", "0.015"], "whole number of 0.01 s ticks"),
        (["--shield", "ttc", "--seed", "-1"], "--seed must be >= 0"),
        (["--shield", "ttc", "--workers", "0"], "--workers must be >= 1"),
        (["--shield", "ttc", "--table-below-m", "0.04"], "--table-below-m must be > radius_m"),
        (["--shield", "ttc", "--workers", "2", "--ray", "auto"], "exclude each other"),
        (["--shield", "ttc", "--ray", "nowhere"], "--ray must be 'auto' or HOST:PORT"),
        (["--shield", "ttc", "--ray", "127.0.0.1:1"], "no Ray cluster answers"),
    ],
)
def test_bad_arguments_are_one_line_and_write_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        falsify.main([*args, "--out", str(out), "--no-progress", "--no-cell"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def test_a_motion_reads_back_in_a_space_with_another_start_bound(tmp_path):
    out = tmp_path / "far"
    args = ["--shield", "iso", *SMALL, "--min-start-gap-m", "0.5", "--no-cell", "--out", str(out)]
    assert falsify.main(args) == 0
    doc = json.loads((out / "falsify.json").read_text())
    shield, space, cfg = FalsifyRun("iso", min_start_gap_m=0.5).make()
    for case in ("worst", "fastest_contact"):
        if doc[case] is None:
            continue
        x = space.encode(doc[case]["params"])[None, :]
        got = falsify_search.evaluate(shield, space, x, cfg)
        assert got["min_sep"][0] == pytest.approx(doc[case]["min_separation_moving_m"], abs=1e-9)
        assert got["contact_speed"][0] == pytest.approx(doc[case]["contact_speed_mps"], abs=1e-9)
        assert doc[case]["params"]["start_gap_m"] >= 0.5


def test_an_interrupted_run_goes_on_from_its_units_with_the_same_numbers(tmp_path, monkeypatch):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    args = ["--shield", "iso", "--budget", "400", "--popsize", "8", "--no-progress", "--no-cell",
            "--workers", "1"]  # fmt: skip
    assert falsify.main([*args, "--out", str(whole)]) == 0
    calls = []

    def interrupted(unit):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(unit.key)
        return falsify_search.run_falsify_unit(unit)

    monkeypatch.setattr(falsify, "run_falsify_unit", interrupted)
    assert falsify.main([*args, "--out", str(cut)]) == 130
    log = (cut / "units.jsonl").read_text().splitlines()
    assert len(log) == 1 + 3 and not (cut / "falsify.json").exists()
    # the process died while writing a fourth line: that unit runs again
    (cut / "units.jsonl").write_text("\n".join(log) + '\n{"key": "random-')
    ran = []

    def counted(unit):
        ran.append(unit.key)
        return falsify_search.run_falsify_unit(unit)

    monkeypatch.setattr(falsify, "run_falsify_unit", counted)
    assert falsify.main([*args, "--out", str(cut)]) == 0
    assert not set(ran) & set(calls)  # what had finished was not run again
    a = json.loads((whole / "falsify.json").read_text())
    b = json.loads((cut / "falsify.json").read_text())
    assert _same(a, b)
    # the log of another run's settings is refused, whole, before anything is written
    before = (cut / "units.jsonl").read_bytes()
    with pytest.raises(SystemExit) as exit_:
        falsify.main([*args[:3], "480", *args[4:], "--out", str(cut)])
    assert exit_.value.code == 2 and (cut / "units.jsonl").read_bytes() == before


def test_ray_gives_the_local_numbers(tmp_path, ray_cluster):
    address, env, _ = ray_cluster
    common = ["--shield", "ttc", "--budget", "160", "--popsize", "8", "--no-progress", "--no-cell"]
    cmd = [sys.executable, "-m", "ttc_gym.benchmarks.falsify", *common]
    local = subprocess.run([*cmd, "--workers", "2", "--out", str(tmp_path / "local")],
                           cwd=ROOT, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert local.returncode == 0, local.stderr
    ray_cmd = [*cmd, "--ray", address, "--out", str(tmp_path / "ray")]
    on_ray = subprocess.run(ray_cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert on_ray.returncode == 0, on_ray.stderr
    a = json.loads((tmp_path / "local" / "falsify.json").read_text())
    b = json.loads((tmp_path / "ray" / "falsify.json").read_text())
    assert b["backend"] == f"ray {address}" and _same(a, b)
