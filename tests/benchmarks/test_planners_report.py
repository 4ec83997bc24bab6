"""planners_report: paired differences by seed, the table and the figure; the ceiling's bound."""

import json

import pytest
from ttc_gym.benchmarks import planner_ceiling, planners_report


def fake(tmp_path, planner, rates):
    d = tmp_path / planner.replace("/", "_")
    d.mkdir()
    rows = [{"seed": s, "targets_per_min": r} for s, r in enumerate(rates)]
    from ttc_gym.agents.evaluate import METRICS

    from ttc_gym.utils.stats import mean_ci95

    metrics = {k: mean_ci95([r["targets_per_min"] for r in rows]) for k in METRICS}
    doc = {
        "planner": planner,
        "shield": "ttc",
        "interaction": "high",
        "episodes": len(rates),
        "seed": 0,
        "metrics": metrics,
        "per_episode": rows,
    }
    (d / "evaluation.json").write_text(json.dumps(doc))
    return d


def test_paired_difference_table_and_figure(tmp_path):
    a = fake(tmp_path, "nearest", [10.0, 12.0, 14.0])
    b = fake(tmp_path, "runs/x/model.zip", [11.0, 13.5, 15.0])
    md = planners_report.main([str(a), str(b), "--out", str(tmp_path / "out"), "--ceiling", "16"])
    # differences 1.0, 1.5, 1.0: mean 1.1667
    assert "paired +1.17" in md and "MaskablePPO (x)" in md
    assert (tmp_path / "out" / "planners.png").read_bytes()[:4] == b"\x89PNG"


def test_unreadable_evaluation_exits_2(tmp_path):
    with pytest.raises(SystemExit) as e:
        planners_report.main([str(tmp_path / "missing")])
    assert e.value.code == 2


def test_ceiling_is_the_sum_of_the_two_rates():
    c = planner_ceiling.ceiling(episodes=1)
    assert 5.0 < c["robot_s_per_token"] < 12.0 and 4.0 < c["human_s_per_token"] < 10.0
    assert c["ceiling_targets_per_min"] == pytest.approx(
        60 / c["robot_s_per_token"] + 60 / c["human_s_per_token"]
    )
    assert c["population"] == "train"
    assert c["whole_token_ceiling_targets_per_min"] <= c["ceiling_targets_per_min"]
    # the held-out population's person of seed 0 is another person: another time per token
    other = planner_ceiling.ceiling(episodes=1, population="test")
    assert other["population"] == "test" and other["robot_s_per_token"] == c["robot_s_per_token"]
    assert other["human_s_per_token"] != c["human_s_per_token"]


def test_whole_token_ceiling_by_hand():
    """12 tokens, a robot at 7.85 s and a person at 4.64 s per token: 4 to the robot (31.4 s)
    and 8 to the person (37.12 s) beat 5 and 7 (39.25 s): 12 in 37.12 s, 19.40 per minute,
    against 20.57 for the sum of the rates. Equal agents split evenly."""
    assert planner_ceiling.whole_token_ceiling(12, 7.85, 4.64) == pytest.approx(720 / 37.12)
    assert planner_ceiling.whole_token_ceiling(4, 5.0, 5.0) == pytest.approx(24.0)
    assert planner_ceiling.whole_token_ceiling(3, 5.0, 5.0) == pytest.approx(18.0)  # 2 and 1
    assert planner_ceiling.whole_token_ceiling(1, 100.0, 4.0) == pytest.approx(15.0)
