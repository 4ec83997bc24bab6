"""``ttc-gym train`` with a set of trials: the same models on a local pool and on Ray, a rerun
that goes on, each model scored on the test people beside nearest-first, one-line errors that
write nothing."""

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml
from ttc_gym.agents.evaluate import evaluate
from ttc_gym.benchmarks import train_grid

from tests.agents.tiny import TINY_HYPERPARAMS
from ttc_gym.utils.stats import mean_ci95

ROOT = Path(__file__).parents[2]
NAMES = ["ttc_seed0_learning_rate=0.001", "ttc_seed0_learning_rate=0.0003"]
TESTED = ("--test-episodes", "2", "--test-seed", "100003")


def cmd(hp, out, *extra):
    return [
        sys.executable, "-m", "ttc_gym.benchmarks.train_grid", "--hyperparams", str(hp),
        "--seeds", "0", "--grid", "learning_rate=0.001,0.0003", "--eval-freq", "16",
        "--eval-episodes", "1", "--out", str(out), *extra,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def hp(tmp_path_factory):
    path = tmp_path_factory.mktemp("hp") / "hp.yml"
    path.write_text(yaml.safe_dump(TINY_HYPERPARAMS))
    return path


@pytest.fixture(scope="module")
def local(hp, tmp_path_factory):
    out = tmp_path_factory.mktemp("grid") / "local"
    run = subprocess.run(cmd(hp, out, "--workers", "2", *TESTED), cwd=ROOT, capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr
    return out


def weights(run: Path) -> bytes:
    with zipfile.ZipFile(run / "model.zip") as z:
        return z.read("policy.pth")


def test_each_trial_is_a_whole_run_and_the_set_is_tabled(local):
    names = ["ttc_seed0_learning_rate=0.001", "ttc_seed0_learning_rate=0.0003"]
    for name in names:
        cfg = yaml.safe_load((local / name / "config.yml").read_text())
        assert cfg["n_timesteps"] == 32 and cfg["seed"] == 0
        assert cfg["hyperparams"]["learning_rate"] == float(name.rsplit("=", 1)[1])
        assert (local / name / "eval" / "evaluations.npz").is_file()
    assert weights(local / names[0]) != weights(local / names[1])  # the grid is applied
    doc = json.loads((local / "grid.json").read_text())
    assert [t["trial"] for t in doc["trials"]] == names
    assert all(t["decisions_per_s"] > 0 and t["curve"] for t in doc["trials"])
    assert (local / "grid.md").read_text().count("| ttc_seed0_") == 2
    assert (local / "learning_curves.png").read_bytes()[:4] == b"\x89PNG"


def test_a_rerun_keeps_the_finished_trials(local, hp):
    before = {p: p.read_bytes() for p in local.rglob("model.zip")}
    tests = {p: p.read_bytes() for p in local.rglob("*evaluation.json")}
    run = subprocess.run(cmd(hp, local, *TESTED), cwd=ROOT, capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "2 trials, 2 done before" in run.stdout and "scoring" not in run.stdout
    assert {p: p.read_bytes() for p in local.rglob("model.zip")} == before
    assert {p: p.read_bytes() for p in local.rglob("*evaluation.json")} == tests  # not redone


def test_each_model_is_scored_on_the_test_people_as_ttc_gym_evaluate_scores_it(local):
    ref = json.loads((local / "nearest_ttc" / "evaluation.json").read_text())
    assert (ref["planner"], ref["population"], ref["episodes"], ref["seed"]) == (
        "nearest", "test", 2, 100003,
    )  # fmt: skip
    rows = {t["trial"]: t for t in json.loads((local / "grid.json").read_text())["trials"]}
    for name in NAMES:
        doc = json.loads((local / name / "test_evaluation.json").read_text())
        assert (doc["shield"], doc["population"], doc["interaction"]) == ("ttc", "test", "high")
        assert [r["seed"] for r in doc["per_episode"]] == [100003, 100004]
        assert doc["planner"] == f"{name}/model.zip"
        # the same model, scored here as `ttc-gym evaluate` scores it: the same episodes
        again = evaluate(
            str(local / name / "model.zip"), "ttc", "high", 2, 100003, 1,
            {"max_episode_s": 20.0, "population": "test"},
        )  # fmt: skip
        assert again["per_episode"] == doc["per_episode"]
        # the paired difference, by hand from the two evaluations' episodes
        diffs = [
            a["targets_per_min"] - b["targets_per_min"]
            for a, b in zip(doc["per_episode"], ref["per_episode"], strict=True)
        ]
        assert rows[name]["test"]["minus_nearest"] == mean_ci95(diffs)
        assert rows[name]["test"]["targets_per_min"] == doc["metrics"]["targets_per_min"]
    md = (local / "grid.md").read_text()
    assert "minus nearest-first, paired" in md and "| ttc_learning_rate=0.001 | 0 |" in md


def test_other_test_settings_score_the_finished_trials_again(local, hp, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(local, out)
    models = {p.relative_to(out): p.read_bytes() for p in out.rglob("model.zip")}
    run = subprocess.run(cmd(hp, out, "--test-episodes", "1", "--test-seed", "100007"),
                         cwd=ROOT, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "2 trials, 2 done before" in run.stdout and run.stdout.count("scoring") == 2
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("model.zip")} == models
    for path in [
        *(out / n / "test_evaluation.json" for n in NAMES),
        out / "nearest_ttc" / "evaluation.json",
    ]:
        doc = json.loads(path.read_text())
        assert [r["seed"] for r in doc["per_episode"]] == [100007]


def test_ray_trains_the_very_models_of_the_local_pool(local, hp, tmp_path, ray_cluster):
    address, env, _ = ray_cluster
    out = tmp_path / "ray"
    run = subprocess.run(cmd(hp, out, "--ray", address, *TESTED), cwd=ROOT,
                         capture_output=True, text=True, timeout=300, env=env)  # fmt: skip
    assert run.returncode == 0, run.stderr
    for name in NAMES:
        assert weights(out / name) == weights(local / name)
        # scored on the cluster, where it trained: the same episodes as on the local pool
        assert (out / name / "test_evaluation.json").read_bytes() == (
            local / name / "test_evaluation.json"
        ).read_bytes()
    doc = json.loads((out / "grid.json").read_text())
    assert doc["backend"] == f"ray {address}"


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--grid", "not_a_field=1,2"], "--grid not_a_field: not a field of"),
        (["--grid", "learning_rate"], "--grid must be NAME=V1,V2"),
        (["--shields", "ttc,bogus"], "'bogus' is not one of"),
        (["--workers", "2", "--ray", "auto"], "exclude each other"),
        (["--test-episodes", "0"], "--test-episodes must be >= 1, got 0"),
        (["--test-episodes", "2", "--test-seed", "-1"], "--test-seed must be >= 0, got -1"),
        (["--imitate", "greedy"], "argument --imitate: invalid choice: 'greedy'"),
        (["--imitate", "nearest", "--imitate-episodes", "0"], "--imitate-episodes must be >= 1"),
    ],
)
def test_bad_settings_are_one_line_and_write_nothing(hp, tmp_path, extra, message):
    out = tmp_path / "out"
    run = subprocess.run([*cmd(hp, out), *extra], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert run.returncode == 2 and message in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and not out.exists()


def test_without_set_flags_it_is_the_single_run(monkeypatch):
    seen = []
    monkeypatch.setattr(train_grid.single, "main", lambda argv: seen.append(argv) or "path")
    assert train_grid.main(["--shield", "iso", "--timesteps", "5"]) == "path"
    assert seen == [["--shield", "iso", "--timesteps", "5"]]


def test_a_warm_started_trial_is_named_so_and_records_its_imitation(hp):
    trial = train_grid.Trial("ttc", 0, (), "high", 16, hp.read_text(), 16, 1, imitate="nearest",
                             imitate_episodes=1)  # fmt: skip
    assert trial.name == "ttc_seed0_imitate=nearest1"
    result = train_grid.run_trial(trial)
    cfg = yaml.safe_load(result["files"]["config.yml"])
    assert cfg["imitate"]["planner"] == "nearest" and cfg["imitate"]["episodes"] == 1
    assert cfg["imitate"]["decisions"] > 0


def test_a_trial_with_the_fetch_decision_is_named_so_and_trains_on_it(hp):
    trial = train_grid.Trial("ttc", 0, (), "high", 16, hp.read_text(), 16, 1, test_episodes=1,
                             fetch_action=True)  # fmt: skip
    assert trial.name == "ttc_seed0_fetch"
    result = train_grid.run_trial(trial)
    cfg = yaml.safe_load(result["files"]["config.yml"])
    assert cfg["env_kwargs"]["fetch_action"] is True
    test = json.loads(result["files"]["test_evaluation.json"])
    assert test["fetch_action"]  # scored on the env it trained on


def test_an_lstm_trial_is_the_very_run_made_locally(hp, tmp_path):
    """``--grid policy=lstm``: the trial trains RecurrentPPO's masked LSTM, and its model is the
    single run's for the same seed to the bit (the weights' bytes)."""
    from ttc_gym.agents import train

    trial = train_grid.Trial("ttc", 0, (("policy", '"lstm"'),), "high", 32, hp.read_text(), 16,
                             1, fetch_action=True)  # fmt: skip
    assert trial.name == "ttc_seed0_policy=lstm_fetch"
    result = train_grid.run_trial(trial)  # one torch thread here from now on, as in a trial
    cfg = yaml.safe_load(result["files"]["config.yml"])
    assert (cfg["algo"], cfg["sampler"]) == ("RecurrentPPO", "lockstep")
    path = train.train(
        "ttc", "high", tmp_path / "run", 32, None, 0, hp, 16, 1, progress=False, subproc=False,
        tensorboard=False, verbose=0, fetch_action=True, policy="lstm",
    )  # fmt: skip
    (tmp_path / "trial").mkdir()
    (tmp_path / "trial" / "model.zip").write_bytes(result["files"]["model.zip"])
    assert weights(tmp_path / "trial") == weights(path.parent)
