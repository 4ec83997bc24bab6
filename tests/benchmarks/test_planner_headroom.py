"""The headroom report's arithmetic, on a study whose numbers are set by hand."""

import pytest
from ttc_gym.benchmarks import planner_ceiling, planner_headroom


def study():
    """Two seeds; the robot 6 s per token alone (10 per minute), the people 5 and 4 s (12 and
    15 per minute), 10 compartments: whole-token ceilings 60 * 10 / 30 = 20 (k = 5: robot 30 s,
    person 25 s; k = 4: person 30 s) and 60 * 10 / 24 = 25 (k = 4: 24 s both)."""
    per = {
        "ttc": [(100, 16.0, 6.0, 0.2), (101, 18.0, 5.0, 0.1)],
        "iso": [(100, 15.0, 5.0, 0.3), (101, 17.0, 4.0, 0.2)],
        "fuzzy_iso": [(100, 15.5, 5.5, 0.25), (101, 17.5, 4.5, 0.15)],
        "none": [(100, 17.0, 8.0, 0.0), (101, 19.0, 9.0, 0.0)],
    }
    evaluations = [
        {"planner": "nearest", "shield": shield, "per_episode": [
            {"seed": s, "targets_per_min": t, "robot_targets_per_min": r, "time_stopped_frac": f,
             "n_stops": 2.0 if shield != "none" else 0.0, "contacts_moving": 0.0}
            for s, t, r, f in rows]}
        for shield, rows in per.items()
    ]  # fmt: skip
    people = [
        {"seed": 100, "human_s_per_token": 5.0, "n": 10},
        {"seed": 101, "human_s_per_token": 4.0, "n": 10},
    ]
    return {"planner": "nearest", "population": "test", "episodes": 2, "seed": 100,
            "robot_s_per_token": 6.0, "people": people, "evaluations": evaluations}  # fmt: skip


def test_each_episode_is_split_into_the_robot_and_the_person_against_their_rates_alone():
    assert planner_ceiling.whole_token_ceiling(10, 6.0, 5.0) == pytest.approx(20.0)
    assert planner_ceiling.whole_token_ceiling(10, 6.0, 4.0) == pytest.approx(25.0)
    rows = planner_headroom.episodes_table(study())
    a, b = rows["ttc"]
    assert a["person"] == pytest.approx(10.0) and a["robot_of_alone"] == pytest.approx(0.6)
    assert a["person_of_alone"] == pytest.approx(10.0 / 12.0)
    assert a["of_ceiling"] == pytest.approx(16.0 / 20.0)
    assert b["person_of_alone"] == pytest.approx(13.0 / 15.0)
    assert b["of_ceiling"] == pytest.approx(18.0 / 25.0)


def test_the_goal_is_read_against_no_shield_and_the_ceiling():
    s = planner_headroom.summary(study())
    assert s["ttc"]["team"] == pytest.approx(17.0) and s["ttc"]["goal"] == pytest.approx(18.7)
    assert s["ttc"]["none_minus_this"] == pytest.approx(1.0)
    assert s["none"]["ceiling"] == pytest.approx(22.5)
    md = planner_headroom.markdown(study())
    # the goal 18.7 against no shield's 18.0 (+3.9 %) and 83.1 % of the 22.5 ceiling
    assert "| `ttc` | 17.00 | 18.70 | +3.9 % | 83.1 % |" in md
    assert "| `none` | 18.00 [" in md and "+1.00 [+1.00, +1.00] (+5.9 %)" in md


def test_the_people_alone_are_those_of_the_evaluated_seeds():
    rows = planner_ceiling.person_alone([5, 6], population="test")
    assert [r["seed"] for r in rows] == [5, 6] and rows[0]["n"] > 0
    one = planner_ceiling.person_alone([6], population="test")
    assert one[0]["human_s_per_token"] == rows[1]["human_s_per_token"]
    assert rows[0]["human_s_per_token"] != rows[1]["human_s_per_token"]


def test_bad_arguments_are_one_line_errors(capsys):
    with pytest.raises(SystemExit) as e:
        planner_headroom.main(["--episodes", "1"])
    assert e.value.code == 2 and "--episodes must be >= 2" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        planner_headroom.main(["--planner", "nobody"])
    assert e.value.code == 2 and "'nobody'" in capsys.readouterr().err


def test_the_written_study_gives_the_same_report_and_one_episode_a_line():
    import json

    text = planner_headroom.to_json(study())
    assert planner_headroom.markdown(json.loads(text)) == planner_headroom.markdown(study())
    rows = [x for x in text.splitlines() if x.strip().startswith('{"seed": 10')]
    assert len(rows) == 2 + 4 * 2 and all(x.rstrip(",").endswith("}") for x in rows)
