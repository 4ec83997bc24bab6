"""``ttc-gym falsify``: its files, the same numbers for the same seed, the search's power on an
unshielded robot, and one-line errors before anything is written."""

import json

import numpy as np
import pytest
from ttc_gym.benchmarks import falsify

from ttc_gym.humans.adversary import HandMotionSpace
from ttc_gym.safety import make_shield
from ttc_gym.sim.adversarial import AdversaryConfig

SMALL = ["--budget", "160", "--popsize", "8", "--no-progress"]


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
    again = tmp_path / "g"
    assert falsify.main(["--shield", "ttc", *SMALL, "--out", str(again)]) == 0
    second = json.loads((again / "falsify.json").read_text())
    assert {k: v for k, v in second.items() if k != "wall_s"} == {
        k: v for k, v in doc.items() if k != "wall_s"
    }
    # the worst case reported is what the simulator gives for its parameters, also with a
    # start bound of the run's own (the cube's coordinates depend on it)
    space = HandMotionSpace(0.02)
    x = space.encode(worst["params"])[None, :]
    again_out = falsify.evaluate(make_shield("ttc"), space, x, AdversaryConfig())
    assert again_out["min_sep"][0] == pytest.approx(worst["min_separation_moving_m"], abs=1e-9)


def test_the_search_finds_contacts_with_no_shield_and_gets_closer_than_random():
    space, cfg = HandMotionSpace(0.3), AdversaryConfig()
    shield = make_shield("none")
    searched = falsify.cma_search(shield, space, cfg, 400, seed=1, popsize=10)
    sampled = falsify.random_search(shield, space, cfg, 400, seed=1)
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
    ],
)
def test_bad_arguments_are_one_line_and_write_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        falsify.main([*args, "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def test_a_motion_reads_back_in_a_space_with_another_start_bound(tmp_path):
    out = tmp_path / "far"
    args = ["--shield", "iso", *SMALL, "--min-start-gap-m", "0.5", "--out", str(out)]
    assert falsify.main(args) == 0
    doc = json.loads((out / "falsify.json").read_text())
    space = HandMotionSpace(0.5)
    for case in ("worst", "fastest_contact"):
        if doc[case] is None:
            continue
        x = space.encode(doc[case]["params"])[None, :]
        got = falsify.evaluate(make_shield("iso"), space, x, AdversaryConfig())
        assert got["min_sep"][0] == pytest.approx(doc[case]["min_separation_moving_m"], abs=1e-9)
        assert got["contact_speed"][0] == pytest.approx(doc[case]["contact_speed_mps"], abs=1e-9)
        assert doc[case]["params"]["start_gap_m"] >= 0.5
