"""The lookahead's student: the teacher's episodes replayed to the bit (against the scripted
planner's own demonstrations as the oracle), a replay that differs stopped by its seed, and a
student fitted, saved and planned with; bad input refused in one line, nothing written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from ttc_gym.agents import evaluate, imitation
from ttc_gym.agents.evaluate import evaluation_metrics, make_env
from ttc_gym.agents.scripted import make_planner
from ttc_gym.benchmarks import lookahead_student as ls

ROOT = Path(__file__).parents[2]
SEEDS = (100_003, 100_004)


KW = {"population": "test", "fetch_action": True, "max_episode_s": 20.0,
      "human_params": {"effort_per_m": 5.0}}  # fmt: skip


@pytest.fixture(scope="module")
def teacher():
    """A file of the lookahead's schema whose 'teacher' is ``late`` (its actions and scores
    recorded by hand), on 20 s episodes of test people who prefer the shorter reach, with the
    fetch decision: the document ``evaluation_doc`` writes, which names both."""
    env = make_env("ttc", "high", KW)
    planner = make_planner("late", env)
    rows = []
    for seed in SEEDS:
        episode = imitation.record(env, planner, seed, 0.9)
        row = evaluation_metrics(episode["info"], float(env.unwrapped.data.time))
        rows.append({"seed": seed, **row, "actions": episode["action"].tolist()})
    env.close()
    doc = evaluate.evaluation_doc("lookahead12", "ttc", "high", 2, SEEDS[0], KW, rows)
    assert doc["max_episode_s"] == 20.0 and doc["person"] == {"effort_per_m": 5.0}
    default = evaluate.evaluation_doc("x", "ttc", "high", 2, 0, {"max_episode_s": 180.0}, rows)
    assert "max_episode_s" not in default  # the env's default is not written
    return json.loads(json.dumps(doc))


def test_the_replays_are_the_teachers_episodes(teacher):
    """The replayed decisions are those of late's own demonstrations on the same env and seeds
    (observations, masks, actions and returns)."""
    replayed = imitation.stack(ls.replay_episodes(teacher, 0.9))
    env_kwargs = {"shield": "ttc", "interaction": "high", **KW}
    oracle = imitation.stack([imitation._demonstrate(("late", env_kwargs, [s], 0.9))[0]
                              for s in SEEDS])  # fmt: skip
    for key in ("obs", "mask", "action", "return", "start"):
        assert np.array_equal(replayed[key], oracle[key]), key
    assert len(replayed["action"]) == sum(len(r["actions"]) for r in teacher["per_episode"])


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda row: row.update(targets_per_min=row["targets_per_min"] + 1e-9),
         "seed 100003: the replay fills .* targets per minute in .* decisions, the file"),
        (lambda row: row.update(actions=row["actions"][:-1]), "past the .* recorded actions"),
        (lambda row: row.update(actions=[*row["actions"], 0]), "seed 100003: the replay fills"),
        (lambda row: row.pop("actions"), "episode 100003 records no actions"),
    ],
)  # fmt: skip
def test_a_replay_that_is_not_the_teachers_episode_is_stopped(teacher, change, match):
    doc = json.loads(json.dumps(teacher))
    change(doc["per_episode"][0])
    with pytest.raises(ValueError, match=match):
        ls.replay_episodes(doc, 0.9)


def test_a_recorded_action_that_the_replay_masks_is_refused():
    replay = ls.Replay([3])
    mask = np.ones(14, bool)
    mask[3] = False
    with pytest.raises(ValueError, match="recorded action 3 at decision 0 is masked"):
        replay.act(None, mask)


def test_a_student_is_fitted_saved_and_plans(teacher, tmp_path):
    path = tmp_path / "teacher.json"
    path.write_text(json.dumps(teacher))
    model = ls.student(path, tmp_path / "student", epochs=300, teacher_weight=2)
    cfg = yaml.safe_load((model.parent / "config.yml").read_text())
    t = cfg["teacher"]
    assert t["seeds"] == list(SEEDS) and t["population"] == "test" and t["weight"] == 2
    assert t["decisions"] == sum(len(r["actions"]) for r in teacher["per_episode"])
    assert t["agreement"] == 1.0  # two short episodes: it learns every one of the decisions
    assert cfg["env_kwargs"]["fetch_action"] is True and cfg["algo"] == "MaskablePPO"
    planner = evaluate.ModelPlanner(model)
    env = make_env("ttc", "high", KW)
    episode = imitation.record(env, planner, SEEDS[0], 0.9)
    assert episode["action"].tolist() == teacher["per_episode"][0]["actions"]


def test_bad_input_is_one_line_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"planner": "x"}))
    for args, message in [
        ([str(tmp_path / "none.json")], "cannot read"),
        ([str(bad)], "not an evaluation of planner_lookahead: no shield, interaction, per_episode"),
        ([str(bad), "--epochs", "0"], "must be >= 1, got 4, 0, 400"),
    ]:
        run = subprocess.run(
            [sys.executable, "-m", "ttc_gym.benchmarks.lookahead_student", *args, "--out",
             str(tmp_path / "out")], cwd=ROOT, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert run.returncode != 0 and "Traceback" not in run.stderr, run.stderr
        assert message in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr
        assert not (tmp_path / "out").exists()
