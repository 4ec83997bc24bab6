"""perf_env and contacts_eval run end to end on tiny settings (their numbers belong to their own
runs; the 200-episode contact goal is the slow test at the bottom)."""

import json

import pytest
from ttc_gym.benchmarks import contacts_eval, perf_env


def test_perf_env_reports_rates_and_ratios(capsys):
    r = perf_env.main(["--decisions", "3", "--repeat", "1", "--async-steps", "0"])
    assert r["decisions_per_s"] > 0 and r["sim_s_per_wall_s"] > 0
    assert r["ratio"] == r["tick_s"] / r["raw_tick_s"] and r["pusher_ratio"] > 0
    for x in (r, r["awake"], r["blind"]):  # the human model's share of the wall time
        assert 0 < x["human_frac"] < 1
    out = capsys.readouterr().out
    assert "Pusher-v5" in out and "the human model:" in out and "coworker:blind" in out


def test_lockstep_bound_by_hand():
    """Steps of 1 or 3 s, half each: two envs in lockstep wait max(X1, X2), 1 s with
    probability 1/4 and 3 s with 3/4, E = 2.5 s, for 2 E[X] = 4 s of work: 1.6x. Equal steps
    lose nothing (2x)."""
    assert perf_env.lockstep_bound([1.0, 3.0], 2) == pytest.approx(1.6)
    assert perf_env.lockstep_bound([2.0, 2.0, 2.0], 2) == pytest.approx(2.0)
    assert perf_env.lockstep_bound([1.0, 3.0], 1) == pytest.approx(1.0)


def test_contacts_eval_writes_json_and_table(tmp_path):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "8", "--out", str(tmp_path)]
    )
    data = json.loads((tmp_path / "contacts_eval.json").read_text())
    assert data["settings"] == doc["settings"] and list(data["settings"]) == ["coworker/high"]
    table = data["settings"]["coworker/high"]
    assert set(table) == set(contacts_eval.SHIELDS)
    for row in table.values():  # hand and arm apart, the fluency metrics, the person's events
        assert {"arm_contacts_moving", "mean_min_separation_m", "startles", "lapses"} <= set(row)
        assert 0 <= row["concurrent_activity_frac"] <= 1
    md = (tmp_path / "contacts_eval.md").read_text()
    assert "## coworker/high" in md and "| ttc |" in md


def test_contacts_eval_takes_several_humans_levels_and_shields(tmp_path):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "4", "--out", str(tmp_path),
         "--humans", "coworker,coworker:blind", "--interaction", "low,high", "--shields", "ttc",
         "--planner", "nearest", "--population", "test"]
    )  # fmt: skip
    assert sorted(doc["settings"]) == [
        "coworker/high", "coworker/low", "coworker:blind/high", "coworker:blind/low"
    ]  # fmt: skip
    assert doc["config"]["population"] == "test"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--interaction", "extreme"], "--interaction must be a comma-separated list"),
        (["--shields", "ttc,laser"], "--shields must be a comma-separated list"),
        (["--humans", "robot"], "--humans: human must be one of"),
    ],
)
def test_contacts_eval_refuses_bad_names_in_one_line(tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as exc:
        contacts_eval.main(["--episodes", "1", "--out", str(tmp_path / "x"), *args])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_no_contact_while_moving_in_200_high_interaction_episodes(tmp_path):
    doc = contacts_eval.main(["--episodes", "200", "--out", str(tmp_path)])
    s = doc["settings"]["coworker/high"]
    for shield in ("ttc", "iso", "fuzzy_iso"):
        assert s[shield]["contacts_moving"] + s[shield]["arm_contacts_moving"] == 0, (
            shield,
            s[shield]["episodes_with_contact_moving"],
        )
    assert s["none"]["contacts_moving"] > 0  # the count can fail
