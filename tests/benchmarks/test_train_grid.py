"""``ttc-gym train`` with a set of trials: the same models on a local pool and on Ray, a rerun
that goes on, one-line errors that write nothing."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml
from ttc_gym.benchmarks import train_grid

from tests.agents.tiny import TINY_HYPERPARAMS

ROOT = Path(__file__).parents[2]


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
    run = subprocess.run(cmd(hp, out, "--workers", "2"), cwd=ROOT, capture_output=True,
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
    run = subprocess.run(cmd(hp, local), cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "2 trials, 2 done before" in run.stdout
    assert {p: p.read_bytes() for p in local.rglob("model.zip")} == before


def test_ray_trains_the_very_models_of_the_local_pool(local, hp, tmp_path, ray_cluster):
    address, env, _ = ray_cluster
    out = tmp_path / "ray"
    run = subprocess.run(cmd(hp, out, "--ray", address), cwd=ROOT, capture_output=True,
                         text=True, timeout=300, env=env)  # fmt: skip
    assert run.returncode == 0, run.stderr
    for name in ("ttc_seed0_learning_rate=0.001", "ttc_seed0_learning_rate=0.0003"):
        assert weights(out / name) == weights(local / name)
    doc = json.loads((out / "grid.json").read_text())
    assert doc["backend"] == f"ray {address}"


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--grid", "not_a_field=1,2"], "--grid not_a_field: not a field of"),
        (["--grid", "learning_rate"], "--grid must be NAME=V1,V2"),
        (["--shields", "ttc,bogus"], "'bogus' is not one of"),
        (["--workers", "2", "--ray", "auto"], "exclude each other"),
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
