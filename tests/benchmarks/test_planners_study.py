"""The planners study's goal checks, on evaluations whose numbers are set by hand."""

import pytest
from ttc_gym.benchmarks import planners_study


def doc(planner, shield, tpm, stops=1.0, contacts=0, population="test", idle=0.2, wait=5.0):
    def m(v):
        return {"mean": v, "ci95": [v - 0.1, v + 0.1]}

    per = [
        {"seed": 100000 + i, "targets_per_min": tpm + d, "n_stops": stops,
         "contacts_moving": contacts if i == 0 else 0}
        for i, d in enumerate((-0.5, 0.0, 0.5))
    ]  # fmt: skip
    keys = ("targets_per_min", "robot_targets_per_min", "time_moving_frac",
            "episode_min_separation_m", "contacts_moving")  # fmt: skip
    metrics = {k: m(tpm if k == "targets_per_min" else 0.1) for k in keys}
    metrics |= {"n_stops": m(stops), "human_idle_frac": m(idle), "human_wait_s": m(wait)}
    return {"planner": planner, "shield": shield, "interaction": "high",
            "population": population, "episodes": 3, "seed": 100000, "metrics": metrics,
            "per_episode": per}  # fmt: skip


def study(model_tpm, model_stops=1.0, contacts=0):
    test = []
    for shield in planners_study.SHIELDS:
        test += [
            doc("random", shield, 12.0),
            doc("nearest", shield, 15.0),
            doc("human_aware", shield, 14.0),
            doc("predictive", shield, 15.5),
            doc("m.zip", shield, model_tpm, model_stops, contacts),
        ]
    train = [doc(p, "ttc", 14.0, population="train") for p in ("nearest", "predictive", "m.zip")]
    c = {"robot_s_per_token": 7.85, "human_s_per_token": 4.6, "ceiling_targets_per_min": 20.7}
    return {"model": "m.zip", "test": test, "train": train, "ceilings": {"train": c, "test": c}}


def test_a_planner_10_percent_ahead_meets_the_goals():
    rows = planners_study.goals(study(16.5))  # +10 % on nearest, +6.5 % on predictive
    assert len(rows) == 2 + 3
    assert "+10.0 % (paired +1.50" in rows[2] and "goal +10 %: met" in rows[2]
    assert "+6.5 % over predictive (goal +5 %: met)" in rows[2]
    assert "not met" not in rows[2] and "| 80 % |" in rows[2]


@pytest.mark.parametrize(
    "kwargs, missed",
    [
        ({"model_tpm": 16.0}, "goal +10 %: **not met**"),
        ({"model_tpm": 16.1}, "over predictive (goal +5 %: **not met**)"),
        ({"model_tpm": 17.0, "model_stops": 1.2}, "1.20 / 1.00 (**not met**)"),
        ({"model_tpm": 17.0, "contacts": 1}, "| 1 (**not met**)"),
    ],
)
def test_each_missed_goal_is_said(kwargs, missed):
    assert all(missed in row for row in planners_study.goals(study(**kwargs))[2:])


def test_the_report_has_the_ceiling_the_gap_and_every_table():
    md = planners_study.markdown(study(16.5))
    assert "| test | 7.85 | 4.60 | 20.70 |" in md
    assert "| nearest | 14.00 | 15.00 | +1.00 (+7.1 %) |" in md
    assert md.count("### Shield") == 4  # three shields on test, ttc on train


def test_two_studies_are_compared_seed_by_seed():
    before, after = study(15.0), study(16.0)
    # one stop storm and a stuck planner before, gone after (random under iso)
    before["test"][5] = doc("random", "iso", 9.0, stops=50.0)
    after["test"] = after["test"][:-1]  # the model under fuzzy_iso: only before, not compared
    after["test"][5]["per_episode"][2]["targets_per_min"] = 13.0  # seed 100002: 9.5 -> 13.0
    md = planners_study.compare(before, after)
    lines = md.splitlines()
    model = next(x for x in lines if x.startswith("| m.zip | `ttc` | test |"))
    assert "| 3 | 15.00 | 16.00 | +1.00 [+1.00, +1.00] | 1.00 (1) | 1.00 (1) | 0 / 0 | 0 / 0 |" in (
        model
    )
    storm = next(x for x in lines if x.startswith("| random | `iso` | test |"))
    # after: 11.5, 12.0, 13.0 against 8.5, 9.0, 9.5: differences 3.0, 3.0, 3.5
    want = "| 9.00 | 12.17 | +3.17 [+2.45, +3.88] | 50.00 (50) | 1.00 (1) | 3 / 0 | 3 / 0 |"
    assert want in storm
    assert not any(x.startswith("| m.zip | `fuzzy_iso` |") for x in lines)
    assert sum(x.startswith("| ") for x in lines) == 1 + 14 + 3  # header, 15 - 1 test, 3 train


def test_compare_names_a_file_that_is_not_a_study(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text('{"episodes": {}}')
    with pytest.raises(SystemExit) as exc:
        planners_study.main(["--compare", str(bad), str(bad), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "is not a planners_study.json" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_arguments_are_one_line_errors_before_anything_runs(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        planners_study.main(["--model", "nearest", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "existing MaskablePPO model .zip, got 'nearest'" in err
    assert not (tmp_path / "out").exists()
    with pytest.raises(SystemExit) as e:
        planners_study.main(["--workers", "0", "--out", str(tmp_path / "out")])
    assert e.value.code == 2 and "--workers >= 1, got 100, 0" in capsys.readouterr().err
