"""The planners that plan with the simulator (benchmarks/planner_lookahead.py), on a 1 x 3 tray."""

import json

import gymnasium as gym
import numpy as np
import pytest
from ttc_gym.agents.evaluate import evaluate
from ttc_gym.agents.scripted import NearestPlanner
from ttc_gym.benchmarks import planner_lookahead, planners_report

import ttc_gym  # noqa: F401

KW = {"population": "test", "tray_rows": 1, "tray_cols": 3, "max_episode_s": 60.0}


def _replay(seed, actions):
    env = gym.make("TrayCollab-v0", shield="ttc", interaction="high", **KW)
    env.reset(seed=seed)
    for a in actions:
        *_, info = env.step(a)
    score = 3 / (float(env.unwrapped.data.time) / 60.0)
    env.close()
    return score, info


def test_clairvoyant_never_below_nearest_and_its_actions_replay_its_score():
    doc = planner_lookahead.evaluate_lookahead("clairvoyant", episodes=2, seed=5, workers=1,
                                               env_kwargs=KW)  # fmt: skip
    nearest = evaluate("nearest", "ttc", "high", 2, 5, 1, KW)["per_episode"]
    gains = []
    for row, base in zip(doc["per_episode"], nearest, strict=True):
        assert row["seed"] == base["seed"] and row["completion_time_s"] is not None
        assert row["targets_per_min"] >= base["targets_per_min"]  # fortified: never below
        gains.append(row["targets_per_min"] - base["targets_per_min"])
        score, info = _replay(row["seed"], row["actions"])  # the env is deterministic
        assert score == pytest.approx(row["targets_per_min"], rel=1e-12)
        assert info["targets_filled_robot"] + info["targets_filled_human"] == 3
        assert row["rollouts"] >= len(row["actions"])
    assert max(gains) > 0  # on seed 6 the person's draws reward a different order
    assert doc["planner"] == "clairvoyant" and doc["metrics"]["targets_per_min"]["n"] == 2


def test_lookahead_scores_each_action_over_sampled_futures():
    """Its first decision against a plain brute force of the documented rule: each allowed
    action's mean over the futures reseeded from [seed, 0, k], nearest-first after it."""
    seed, futures = 6, 2
    doc = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=seed, workers=1,
                                               futures=futures, env_kwargs=KW)  # fmt: skip
    row = doc["per_episode"][0]
    env = gym.make("TrayCollab-v0", shield="ttc", interaction="high", **KW)
    nearest = NearestPlanner(env=env)
    obs, _ = env.reset(seed=seed)
    mask = env.unwrapped.action_masks()
    default = nearest.act(obs, mask)
    means = {}
    for a in np.flatnonzero(mask):
        scores = []
        for k in range(futures):
            env.reset(seed=seed)
            env.unwrapped.np_random.bit_generator.state = np.random.default_rng(
                [seed, 0, k]
            ).bit_generator.state
            obs, _, term, trunc, info = env.step(int(a))
            while not (term or trunc):
                obs, _, term, trunc, info = env.step(nearest.act(obs, env.unwrapped.action_masks()))
            filled = info["targets_filled_robot"] + info["targets_filled_human"]
            scores.append(filled / (float(env.unwrapped.data.time) / 60.0))
        means[int(a)] = np.mean(scores)
    env.close()
    best = max(means, key=means.get)
    assert row["actions"][0] == (best if means[best] > means[default] else default)
    again = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=seed, workers=1,
                                                 futures=futures, env_kwargs=KW)  # fmt: skip
    assert again["per_episode"][0]["actions"] == row["actions"]  # seeded: the same episode
    assert doc["planner"] == "lookahead2" and doc["futures"] == 2
    first = row["decisions"][0]  # what deviating from nearest-first is worth there
    assert first["allowed"] == len(means) and first["step"] == 0
    assert first["nearest"] == default and first["choice"] == row["actions"][0]
    assert first["upper"] == pytest.approx(max(means.values()) - means[default], abs=1e-12)
    assert row["advantage_upper"] == pytest.approx(sum(d["upper"] for d in row["decisions"]))


def test_with_the_fetch_decision_the_rollouts_follow_late():
    """With the fetch decision the base heuristic is late: the clairvoyant planner never ends
    below late on a seed, the lookahead's first decision has late's fetch as its default, and
    the documents say which base they followed."""
    kw = {**KW, "fetch_action": True}
    doc = planner_lookahead.evaluate_lookahead("clairvoyant", episodes=2, seed=5, workers=1,
                                               env_kwargs=kw)  # fmt: skip
    late = evaluate("late", "ttc", "high", 2, 5, 1, kw)["per_episode"]
    fetch = 3 + 1  # the 1 x 3 tray: compartments 0-2, the wait 3, the fetch 4
    for row, base in zip(doc["per_episode"], late, strict=True):
        assert row["targets_per_min"] >= base["targets_per_min"]  # fortified over late
        assert fetch in row["actions"]
    assert doc["fetch_action"] is True and doc["base"] == "late"
    look = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=5, workers=1,
                                                futures=1, env_kwargs=kw)  # fmt: skip
    first = look["per_episode"][0]["decisions"][0]
    assert first["step"] == 0 and first["nearest"] == fetch  # late fetches first
    plain = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=5, workers=1,
                                                 futures=1, env_kwargs=KW)  # fmt: skip
    assert plain["fetch_action"] is False and plain["base"] == "nearest"
    assert plain["per_episode"][0]["decisions"][0]["nearest"] < 3  # nearest-first fills


def test_with_the_planners_as_candidates_it_scores_only_their_two_actions():
    """``candidates="planners"``: at each decision only late's and nearest-first's actions are
    scored (one when they agree), and the first decision's choice is the better mean of the
    two over the futures, as with every allowed action scored."""
    kw = {**KW, "fetch_action": True}
    doc = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=5, workers=1,
                                               futures=2, env_kwargs=kw,
                                               candidates="planners")  # fmt: skip
    full = planner_lookahead.evaluate_lookahead("lookahead", episodes=1, seed=5, workers=1,
                                                futures=2, env_kwargs=kw)  # fmt: skip
    assert doc["planner"] == "lookahead2_planners" and doc["candidates"] == "planners"
    decisions = doc["per_episode"][0]["decisions"]
    assert decisions and all(d["allowed"] == 2 for d in decisions)  # never more than theirs
    first, every = decisions[0], full["per_episode"][0]["decisions"][0]
    assert first["allowed"] < every["allowed"] and first["nearest"] == every["nearest"] == 4
    with pytest.raises(ValueError, match="candidates 'planners' needs the lookahead"):
        planner_lookahead.evaluate_lookahead("clairvoyant", env_kwargs=kw, candidates="planners")
    with pytest.raises(ValueError, match="candidates must be one of all, planners"):
        planner_lookahead.evaluate_lookahead("lookahead", env_kwargs=kw, candidates="some")


def test_cli_writes_an_evaluation_that_pairs_with_nearest(tmp_path):
    doc = planner_lookahead.main(
        ["--episodes", "1", "--seed", "5", "--workers", "1", "--max-episode-s", "3",
         "--out", str(tmp_path)]
    )  # fmt: skip
    saved = json.loads((tmp_path / "evaluation.json").read_text())
    assert saved["planner"] == "clairvoyant" and saved["population"] == "test"
    assert saved["per_episode"][0]["actions"] == doc["per_episode"][0]["actions"]
    assert planners_report.paired_difference(saved, saved)["mean"] == 0.0


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--futures", "0"], "--futures must be >= 1, got 0"),
        (["--episodes", "0"], "--episodes must be >= 1, got 0"),
        (["--seed", "-1"], "--seed must be >= 0, got -1"),
        (["--max-episode-s", "0"], "max_episode_s"),
        (["--planner", "oracle"], "invalid choice: 'oracle'"),
        (["--candidates", "planners"], "--candidates planners needs --planner lookahead"),
    ],
)
def test_cli_refuses_bad_values_in_one_line(tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as exc:
        planner_lookahead.main([*args, "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_advantages_by_hand():
    """Means 13, 13.5 and 14.5: the best mean is 1.5 above the default's (biased up); on the
    even futures action 1 is best (15 against 12 and 9) and on the odd ones it scores 12
    against the default's 14: -2."""
    scores = {0: [10, 12, 14, 16], 1: [14, 11, 16, 13], 2: [9, 20, 9, 20]}
    adv = planner_lookahead._advantages(scores, default=0)
    assert adv == {"upper": pytest.approx(1.5), "split": pytest.approx(-2.0)}
    tie = planner_lookahead._advantages({0: [1, 2], 1: [1, 5]}, default=0)  # tie: the default
    assert tie == {"upper": pytest.approx(1.5), "split": 0.0}
    assert planner_lookahead._advantages({0: [3.0], 1: [4.0]}, default=0)["split"] is None
