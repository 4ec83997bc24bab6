"""paired_report: one planner against others on the same seeds, over several metrics, across
evaluation.json and timing.json files; bad input refused in one line before anything is written."""

import json

import pytest
from ttc_gym.benchmarks import paired_report


def doc(planner, rows, shield="ttc", population="test", **extra):
    return {
        "planner": planner,
        "shield": shield,
        "interaction": "high",
        "population": population,
        "episodes": len(rows),
        "seed": rows[0]["seed"],
        "metrics": {},
        "per_episode": rows,
        **extra,
    }


def rows(seeds, tpm, stops):
    return [
        {"seed": s, "targets_per_min": t, "n_stops": n}
        for s, t, n in zip(seeds, tpm, stops, strict=True)
    ]


@pytest.fixture
def files(tmp_path):
    """A model's evaluation.json (seeds 0-3) and a timing.json of nearest (0-3, without the
    fetch decision) and late (1-4)."""
    model = tmp_path / "model"
    model.mkdir()
    (model / "evaluation.json").write_text(
        json.dumps(
            doc(
                "agents/models/m/model.zip",
                rows([0, 1, 2, 3], [11.0, 12.0, 13.0, 15.0], [1, 2, 3, 1]),
                fetch_action=True,
            )
        )
    )
    timing = tmp_path / "timing.json"
    timing.write_text(
        json.dumps(
            [
                doc("nearest", rows([0, 1, 2, 3], [10.0, 12.0, 12.0, 13.0], [2, 2, 4, 2])),
                doc("late", rows([1, 2, 3, 4], [12.5, 12.0, 14.0, 99.0], [2, 3, 1, 0])),
            ]
        )
    )
    return model, timing


def test_pairs_on_the_seeds_all_ran_hand_computed(files, tmp_path):
    model, timing = files
    out = tmp_path / "out"
    md = paired_report.main(
        [str(model), str(timing), "--planner", "m", "--against", "nearest,late",
         "--metrics", "targets_per_min,n_stops", "--out", str(out)]
    )  # fmt: skip
    (table,) = json.loads((out / "paired.json").read_text())
    # seeds 1-3 are common to all three: model 12, 13, 15; nearest 12, 12, 13; late 12.5, 12, 14
    assert table["episodes"] == 3 and table["seeds"] == [1, 3]
    tpm = table["metrics"]["targets_per_min"]
    assert tpm["mean"] == pytest.approx({"m": 40 / 3, "nearest": 37 / 3, "late": 38.5 / 3})
    assert tpm["minus nearest"]["mean"] == pytest.approx(1.0)  # 0, 1, 2
    half = 4.302653 / 3**0.5  # t(0.975, 2) times the differences' sd (1) over sqrt(3)
    assert tpm["minus nearest"]["ci95"] == pytest.approx([1 - half, 1 + half], rel=1e-5)
    assert tpm["minus late"]["mean"] == pytest.approx(0.5)  # -0.5, 1, 1
    stops = table["metrics"]["n_stops"]
    assert stops["minus nearest"]["mean"] == pytest.approx(-2 / 3)  # 0, -1, -1
    assert "| targets_per_min | 13.33 | 12.33 | 12.83 | +1.000 [-1.484, +3.484] |" in md
    assert (out / "paired.md").read_text() == md


def test_default_pairs_with_every_other_planner_and_groups_by_shield(files, tmp_path):
    model, timing = files
    iso = tmp_path / "iso.json"
    iso.write_text(json.dumps(doc("nearest", rows([0], [1.0], [0]), shield="iso")))
    md = paired_report.main([str(model), str(timing), str(iso), "--planner", "m"])
    # the iso group has no "m": only the ttc group is reported, against both others
    assert md.count("### Shield") == 1 and "m minus nearest | m minus late" in md
    # the default metrics: those every episode records (here only these two)
    assert "| targets_per_min |" in md and "| n_stops |" in md and "human_wait_s" not in md


def test_a_non_finite_value_is_left_out_of_its_difference(tmp_path):
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    a.write_text(json.dumps(doc("a", rows([0, 1, 2], [1.0, float("nan"), 3.0], [0, 0, 0]))))
    b.write_text(json.dumps(doc("b", rows([0, 1, 2], [0.0, 5.0, 1.0], [0, 0, 0]))))
    out = tmp_path / "o"
    paired_report.main([str(a), str(b), "--planner", "a", "--out", str(out)])
    (table,) = json.loads((out / "paired.json").read_text())
    d = table["metrics"]["targets_per_min"]["minus b"]
    assert d["mean"] == pytest.approx(1.5) and d["n"] == 2  # 1 and 2; seed 1 dropped


@pytest.mark.parametrize(
    "args, message",
    [
        (["--planner", "x"], "--planner: 'x' is in none of the files (there: late, m, nearest)"),
        (["--planner", "m", "--against", "predictive"], "--against: 'predictive' needs one"),
        (["--planner", "m", "--against", "m"], "--against must not name --planner 'm'"),
        (["--planner", "m", "--metrics", "speed"], "--metrics: 'speed' is not in every episode"),
        (["--planner", "m", "--metrics", ","], "--metrics must name at least one"),
    ],
)
def test_bad_input_is_refused_in_one_line_and_writes_nothing(
    files, tmp_path, capsys, args, message
):
    model, timing = files
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        paired_report.main([str(model), str(timing), "--out", str(out), *args])
    assert exc.value.code != 0
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_a_file_that_is_not_an_evaluation_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"planner": "x"}))
    with pytest.raises(SystemExit):
        paired_report.main([str(bad), "--planner", "x"])
    assert "is not an evaluation" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        paired_report.main([str(tmp_path), "--planner", "x"])
    assert "holds no evaluation.json or timing.json" in capsys.readouterr().err
