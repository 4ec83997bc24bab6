"""perf_env and contacts_eval run end to end on tiny settings (their numbers belong to their own
runs; the 200-episode contact goal is the slow test at the bottom)."""

import json

import pytest
from ttc_gym.benchmarks import contacts_eval, perf_env


def test_perf_env_reports_rates_and_ratios(capsys):
    r = perf_env.main(["--decisions", "3", "--repeat", "1", "--async-steps", "0"])
    assert r["decisions_per_s"] > 0 and r["sim_s_per_wall_s"] > 0
    assert r["ratio"] == r["tick_s"] / r["raw_tick_s"] and r["pusher_ratio"] > 0
    assert "Pusher-v5" in capsys.readouterr().out


def test_contacts_eval_writes_json_and_table(tmp_path):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "8", "--out", str(tmp_path)]
    )
    data = json.loads((tmp_path / "contacts_eval.json").read_text())
    assert data["shields"] == doc["shields"] and set(data["shields"]) == set(contacts_eval.SHIELDS)
    assert "| ttc |" in (tmp_path / "contacts_eval.md").read_text()


@pytest.mark.slow
def test_no_contact_while_moving_in_200_high_interaction_episodes(tmp_path):
    doc = contacts_eval.main(["--episodes", "200", "--out", str(tmp_path)])
    s = doc["shields"]
    for shield in ("ttc", "iso", "fuzzy_iso"):
        assert s[shield]["contacts_moving"] == 0, (
            shield,
            s[shield]["episodes_with_contact_moving"],
        )
    assert s["none"]["contacts_moving"] > 0  # the count can fail
