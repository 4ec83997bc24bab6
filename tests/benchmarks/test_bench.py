"""``ttc-gym bench``: presets, one-line errors before anything is written, a run and its files,
resume, a failed unit, Ctrl-C, and the same rows from a local Ray cluster as from the pool."""

import csv
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ttc_gym.benchmarks import bench, cli
from ttc_gym.benchmarks.suite import runner
from ttc_gym.benchmarks.suite.units import COLUMNS

from tests.benchmarks.ray_cluster import ray_env

ROOT = Path(__file__).parents[2]
SMALL = [
    "--shields",
    "ttc,none",
    "--planners",
    "nearest",
    "--episodes",
    "2",
    "--max-episode-s",
    "8",
]


def _bench(args, out):
    return bench.main([*args, "--out", str(out), "--no-progress"])


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_presets_and_overrides():
    quick = bench.parse_args([])
    assert quick.preset == "quick" and quick.shields == ["ttc", "iso", "fuzzy_iso", "none"]
    assert quick.planners == ["nearest", "human_aware"] and quick.episodes == 20
    full = bench.parse_args(["--full", "--shields", "ttc", "iso,ttc", "--episodes", "3"])
    assert full.interaction == ["low", "medium", "high"] and full.humans == ["coworker"]
    assert full.shields == ["ttc", "iso"] and full.episodes == 3
    assert len(bench.validate(full)) == 2 * 1 * 3 * 3 * 3


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--shields", "ttc,laser"], "unknown shield 'laser': --shields takes"),
        (["--episodes", "-3"], "--episodes must be >= 1, got -3"),
        (["--episodes", "many"], "argument --episodes: invalid int value: 'many'"),
        (["--interaction", "extreme"], "unknown interaction level 'extreme'"),
        (["--humans", "robot"], "human must be one of"),
        (["--planners", "oracle"], "planner must be one of"),
        (["--seed", "-1"], "--seed must be >= 0"),
        (["--workers", "0"], "--workers must be >= 1, got 0"),
        (["--quick", "--full"], "not allowed with argument"),
        (["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster answers at 127.0.0.1:1"),
        (["--ray", "nowhere"], "--ray must be 'auto' or HOST:PORT, got 'nowhere'"),
        (["--shields", ""], "--shields needs at least one name, got none"),
        (["--planners", ","], "--planners needs at least one name, got none"),
        (["--max-episode-s", "inf"], "--max-episode-s must be a number of seconds in [0.01"),
        (["--max-episode-s", "1e-9"], "--max-episode-s must be a number of seconds in [0.01"),
        (["--max-episode-s", "nan"], "--max-episode-s must be a number of seconds in [0.01"),
        (["--sweep", "ttstop_s"], "--sweep takes NAME=V1,V2,..., got 'ttstop_s'"),
        (["--sweep", "ttstop_s=0.3,-1"], "--sweep ttstop_s=-1: ttstop_s must be a finite"),
        (["--sweep", "stopping_time_s=0.1"], "write shield.stopping_time_s or env.stopping_time_s"),
        (["--sweep", "ttstop_s=1", "--sweep", "ttstop_s=2"], "--sweep ttstop_s is given twice"),
        (["--shields", "iso", "--sweep", "ttstop_s=1"], "a parameter of ttc, ttc_scaled, none"),
    ],
)
def test_bad_arguments_end_with_one_line_and_exit_2_writing_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        _bench(args, out)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def _bad_files(tmp_path: Path) -> dict[str, Path]:
    files = {
        "replay.csv": b"t_s,x_m,y_m,z_m\n0,0,0,0\n1,zero,0,0\n",
        "utf16.csv": "t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n".encode("utf-16"),
        "corrupt.zip": b"PK\x03\x04 not really a zip",
        "hand.csv": b"t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n",
    }
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    return {name: tmp_path / name for name in files}


@pytest.mark.parametrize(
    ("option", "file", "needle"),
    [
        ("--humans", "replay.csv", "line 3: ['1', 'zero', '0', '0'] are not all numbers"),
        ("--humans", "utf16.csv", "it is not UTF-8 text"),
        ("--planners", "corrupt.zip", "cannot be loaded as a MaskablePPO model"),
        ("--planners", "hand.csv", "cannot be loaded as a MaskablePPO model"),
    ],
)
def test_files_that_doom_every_unit_are_refused_before_anything_is_written(
    tmp_path, capsys, option, file, needle
):
    path = _bad_files(tmp_path)[file]
    value = f"replay:{path}" if option == "--humans" else str(path)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        _bench([*SMALL, option, value], out)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def test_an_out_that_cannot_be_written_is_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "f").write_text("x")
    with pytest.raises(SystemExit) as exit_:
        _bench(SMALL, tmp_path / "f" / "sub")  # a path through a file
    err = capsys.readouterr().err
    assert (
        exit_.value.code == 2
        and err == f"error: cannot write into --out {tmp_path / 'f' / 'sub'}: Not a directory\n"
    )

    def read_only(self, *args, **kwargs):  # as on a read-only filesystem (root ignores modes)
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(Path, "mkdir", read_only)
    with pytest.raises(SystemExit) as exit_:
        _bench(SMALL, tmp_path / "ro")
    err = capsys.readouterr().err
    assert (
        exit_.value.code == 2 and err.endswith(": Read-only file system\n") and err.count("\n") == 1
    )
    assert not (tmp_path / "ro").exists()


def test_an_out_that_is_a_file_or_a_foreign_folder_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    for out, needle in ((tmp_path / "f", "got the file"), (tmp_path / "other", "no episodes.csv")):
        with pytest.raises(SystemExit):
            _bench(SMALL, out)
        assert needle in capsys.readouterr().err
    assert (tmp_path / "f").read_text() == "x"
    assert sorted(p.name for p in (tmp_path / "other").iterdir()) == ["notes.txt"]


def test_a_run_writes_its_files_and_a_rerun_resumes(tmp_path, capsys):
    out = tmp_path / "bench"
    assert _bench([*SMALL, "--workers", "2"], out) == 0
    printed = capsys.readouterr().out
    assert "## Per shield (all settings pooled)" in printed and "| ttc | 2 |" in printed
    for name in bench.FILES:
        assert (out / name).stat().st_size > 0, name
    rows = _rows(out / "episodes.csv")
    assert list(rows[0]) == [n for n, _ in COLUMNS]
    assert [(r["shield"], r["seed"]) for r in rows] == [
        ("ttc", "100000"),
        ("none", "100000"),
        ("ttc", "100001"),
        ("none", "100001"),
    ]
    assert (out / "summary.md").read_text() == printed
    stats = json.loads((out / "stats.json").read_text())
    assert stats["headline"]["none"]["episodes"] == 2
    assert (out / "tradeoff.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    first = (out / "episodes.csv").read_text()

    assert _bench([*SMALL, "--workers", "1"], out) == 0  # everything on disk: nothing runs
    run = json.loads((out / "run.json").read_text())
    assert (run["ran"], run["resumed"]) == (0, 4)
    lines = first.splitlines(keepends=True)
    (out / "episodes.csv").write_text("".join(lines[:-1]) + lines[-1][:20])  # torn last row
    assert _bench([*SMALL, "--workers", "1"], out) == 0
    run = json.loads((out / "run.json").read_text())
    assert (run["ran"], run["resumed"]) == (1, 3)
    assert (out / "episodes.csv").read_text() == first  # the same row again, in its place

    assert _bench([*SMALL, "--episodes", "3", "--workers", "1"], out) == 0  # a bigger matrix
    run = json.loads((out / "run.json").read_text())
    assert (run["ran"], run["resumed"], run["units"]) == (2, 4, 6)


def test_a_sweep_runs_each_value_and_writes_the_frontier(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = [*SMALL[:-2], "--max-episode-s", "4", "--episodes", "1", "--shields", "ttc,iso"]
    args += ["--sweep", "ttstop_s=0.25,0.5", "--sweep", "env.nominal_speed_mps=0.4"]
    assert _bench([*args, "--workers", "2"], out) == 0
    printed = capsys.readouterr().out
    assert "## shield.ttstop_s = 0.25, 0.5" in printed and "| iso | default | 1 |" in printed
    rows = _rows(out / "episodes.csv")
    assert [(r["shield"], r["params"]) for r in rows] == [
        ("ttc", "shield.ttstop_s=0.25"),
        ("ttc", ""),  # ttstop_s 0.5 is the default: the unit a plain run has
        ("ttc", "env.nominal_speed_mps=0.4"),
        ("iso", ""),
        ("iso", "env.nominal_speed_mps=0.4"),
    ]
    assert (out / "frontier.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "tradeoff.png").exists()
    stats = json.loads((out / "stats.json").read_text())
    assert [e["parameter"] for e in stats["sweeps"]] == ["shield.ttstop_s", "env.nominal_speed_mps"]
    assert json.loads((out / "run.json").read_text())["sweeps"][1]["values"] == [0.4]
    # a plain run into the same folder reuses the default units' rows
    assert _bench([*args[:-4], "--workers", "1"], out) == 0
    run = json.loads((out / "run.json").read_text())
    assert (run["ran"], run["resumed"]) == (0, 2)


def _fails_at_ttc(unit):
    if unit.shield == "ttc" and unit.seed == 100001:
        raise RuntimeError("the simulator fell over")
    return ORIGINAL(unit)


ORIGINAL = runner.run_unit


def test_a_unit_that_fails_twice_is_reported_and_the_exit_code_is_1(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(runner, "run_unit", _fails_at_ttc)
    out = tmp_path / "bench"
    assert _bench([*SMALL, "--workers", "1"], out) == 1
    cap = capsys.readouterr()
    assert (
        "failed twice: ttc/coworker/high/nearest/100001/8.0/train: RuntimeError: the simulator"
        in cap.err
    )
    assert "## Units that failed twice" in cap.out
    run = json.loads((out / "run.json").read_text())
    assert run["failed"][0]["attempts"] == 2 and run["retried"] == 1
    assert len(_rows(out / "episodes.csv")) == 3
    monkeypatch.setattr(runner, "run_unit", ORIGINAL)
    assert _bench([*SMALL, "--workers", "1"], out) == 0  # the rerun runs only the failed one
    assert json.loads((out / "run.json").read_text())["ran"] == 1


def _cmd(*args):
    return [sys.executable, "-m", "ttc_gym.benchmarks.bench", *args, "--no-progress"]


CTRL_C_ARGS = ["--shields", "ttc", "--planners", "nearest", "--episodes", "40"]
CTRL_C_ARGS += ["--max-episode-s", "5", "--workers", "2"]


def _default_sigint() -> None:
    """In the child: Ctrl-C's default disposition. A test run started in the background of a
    non-interactive shell (nohup, ``cmd &``) inherits SIGINT ignored, and Python keeps it
    ignored: the bench would then (rightly) not see the Ctrl-C these tests send."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _bench_with_rows(out: Path) -> tuple[subprocess.Popen, Path]:
    """A 40-episode bench in a subprocess, once two episodes are on disk (or after 120 s)."""
    proc = subprocess.Popen(
        _cmd(*CTRL_C_ARGS, "--out", str(out)), cwd=ROOT, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    csv_path = out / "episodes.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
        not csv_path.exists() or csv_path.read_text().count("\n") < 3
    ):
        time.sleep(0.05)
    return proc, csv_path


def test_ctrl_c_keeps_the_finished_episodes_and_the_rerun_goes_on(tmp_path):
    out = tmp_path / "bench"
    proc, csv_path = _bench_with_rows(out)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    assert "interrupted:" in err and "run the same command to go on" in err
    kept = _rows(csv_path)
    assert 2 <= len(kept) < 40
    assert not (out / "summary.md").exists()
    done = subprocess.run(
        _cmd(*CTRL_C_ARGS, "--out", str(out)), cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "run.json").read_text())["resumed"] == len(kept)
    final = {r["unit"]: r for r in _rows(csv_path)}
    assert len(final) == 40 and all(final[r["unit"]] == r for r in kept)  # kept, unchanged


def _children(pid: int) -> set[int]:
    """The live (not zombie) processes whose parent is ``pid``, from /proc."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("interrupts", [2, 3])
def test_any_number_of_ctrl_c_end_with_130_and_leave_no_process(tmp_path, interrupts):
    """Two or three SIGINTs 50 ms apart: exit 130, the finished rows kept, every worker gone
    (the second one used to hang the parent in the pool's shutdown, a third orphaned them)."""
    out = tmp_path / "bench"
    proc, csv_path = _bench_with_rows(out)
    workers = _children(proc.pid)
    assert proc.poll() is None, f"the bench ended before the interrupt: {proc.stderr.read()}"
    assert len(workers) >= 2, "the pool's workers should be running"
    for _ in range(interrupts):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert 2 <= len(_rows(csv_path)) < 40
    time.sleep(0.5)  # orphans would be re-parented and still running by now
    assert not [pid for pid in workers if _alive(pid)]


def test_ray_and_the_local_pool_give_identical_rows(tmp_path, ray_cluster):
    address, env, _ = ray_cluster
    common = [*SMALL, "--humans", "coworker", "replay"]
    local = subprocess.run(
        _cmd(*common, "--workers", "2", "--out", str(tmp_path / "local")),
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert local.returncode == 0, local.stderr
    on_ray = subprocess.run(
        _cmd(*common, "--ray", address, "--out", str(tmp_path / "ray")),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert on_ray.returncode == 0, on_ray.stderr
    assert json.loads((tmp_path / "ray" / "run.json").read_text())["backend"].startswith("ray ")
    a = (tmp_path / "local" / "episodes.csv").read_text()
    b = (tmp_path / "ray" / "episodes.csv").read_text()
    assert a == b and a.count("\n") == 1 + 8
    assert (tmp_path / "local" / "summary.md").read_text() == (
        tmp_path / "ray" / "summary.md"
    ).read_text()


def test_ray_without_the_token_is_one_line_and_writes_nothing(tmp_path, ray_cluster):
    address, _, base = ray_cluster
    home = tmp_path / "home"
    home.mkdir()
    proc = subprocess.run(
        _cmd(*SMALL, "--ray", address, "--out", str(tmp_path / "out")),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env=ray_env(home, None),
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --ray {address}: cannot connect")
    assert "token" in lines[0] and "RAY_AUTH_TOKEN_PATH" in lines[0]
    assert not (tmp_path / "out").exists() and not any(home.iterdir())


def test_the_console_script_dispatches_bench_with_its_exit_code(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "--help"])
    assert exit_.value.code == 0 and "--ray ADDRESS" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "--shields", "laser", "--out", str(tmp_path / "x")])
    assert exit_.value.code == 2


def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path, capsys):
    import fcntl

    out = tmp_path / "bench"
    out.mkdir()
    with open(out / bench.LOCK, "a") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running bench holds it
        with pytest.raises(SystemExit) as exit_:
            _bench(SMALL, out)
        assert exit_.value.code == 2
        assert "another ttc-gym bench is writing into --out" in capsys.readouterr().err
        assert (out / bench.LOCK).exists()  # the running one's lock is left alone
    assert sorted(p.name for p in out.iterdir()) == [bench.LOCK]


def _headline_table(markdown: str) -> list[str]:
    lines = markdown.splitlines()
    start = lines.index("## Per shield (all settings pooled)") + 2
    return [line for line in lines[start:] if line.startswith("|")][: 2 + 4]


@pytest.mark.slow
def test_the_readme_shows_the_table_that_bench_quick_prints(tmp_path):
    """The README's first command, run here (about 2 minutes on 2 cores)."""
    assert _bench(["--quick"], tmp_path / "quick") == 0
    printed = _headline_table((tmp_path / "quick" / "summary.md").read_text())
    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- bench-quick -->\n")[1].split("<!-- /bench-quick -->")[0]
    assert block.splitlines() == printed


def test_an_immutable_out_folder_is_one_line(tmp_path, capsys):
    """``chattr +i``: even root cannot write there. Where the filesystem or the user cannot
    set the flag, the case is skipped (the read-only test above covers the same path)."""
    out = tmp_path / "frozen"
    out.mkdir()
    if shutil.which("chattr") is None:
        pytest.skip("no chattr on this machine")
    if subprocess.run(["chattr", "+i", str(out)], capture_output=True).returncode != 0:
        pytest.skip("this filesystem or user cannot make a folder immutable")
    try:
        with pytest.raises(SystemExit) as exit_:
            _bench(SMALL, out)
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and err.count("\n") == 1
        assert err.startswith(f"error: cannot write into --out {out}: Operation not permitted")
        assert not any(out.iterdir())
    finally:
        subprocess.run(["chattr", "-i", str(out)], capture_output=True)


def test_the_population_reaches_every_unit(tmp_path, capsys):
    from ttc_gym.benchmarks import bench

    args = bench.parse_args(["--population", "test", "--episodes", "1", "--out", str(tmp_path)])
    units = bench.validate(args)
    assert {u.population for u in units} == {"test"} and units[0].key.endswith("/test")
    with pytest.raises(SystemExit) as exc:
        bench.parse_args(["--population", "visitors"])
    assert exc.value.code == 2 and "--population" in capsys.readouterr().err
