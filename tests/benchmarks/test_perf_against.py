"""perf_against measures this checkout and an earlier revision, each in its own process, the
revision's package imported from its own extracted tree (the speed itself belongs to the
benchmark's own run, not to CI)."""

import subprocess

import pytest
from ttc_gym.benchmarks import perf_against


def test_it_measures_both_and_the_revision_is_the_package_it_imported(capsys, monkeypatch):
    imported = []
    measure = perf_against.measure

    def spy(pythonpath, decisions, rounds, cold=False):
        assert not cold
        result = measure(pythonpath, decisions, rounds, cold)
        imported.append((pythonpath, result["package"]))
        return result

    monkeypatch.setattr(perf_against, "measure", spy)
    out = perf_against.main(["HEAD", "--decisions", "1", "--rounds", "2", "--pairs", "1"])
    head = subprocess.run(
        ["git", "-C", str(perf_against.ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert out["rev"] == head and len(out["pairs"]) == 1
    pair = out["pairs"][0]
    assert pair["now"] > 0 and pair["then"] > 0 and pair["ratio"] == pair["now"] / pair["then"]
    (now, now_pkg), (then, then_pkg) = imported
    assert now is None and then is not None
    assert then_pkg.startswith(str(then)) and not now_pkg.startswith(str(then))
    assert "ratio median" in capsys.readouterr().out


def test_cold_gives_each_process_an_empty_numba_cache_and_compares_the_start_up(
    capsys, monkeypatch
):
    """--cold: every process runs with a Numba cache folder of its own that is empty when it
    starts (so that it compiles what it runs) and gone after it; the start-up ratio is then's
    over now's. The processes are stand-ins here: a real cold start compiles for many seconds."""
    import json
    import os

    seen = []

    def run(cmd, env, **kwargs):
        cache = env.get("NUMBA_CACHE_DIR")
        seen.append(cache)
        assert cache and os.path.isdir(cache) and not os.listdir(cache)
        start = 2.0 if len(seen) % 2 == 0 else 1.0  # the revision's (then) processes: 2 s
        result = {"package": "", "files": [], "rates": [10.0 * len(seen)], "start_s": start}
        return subprocess.CompletedProcess(cmd, 0, json.dumps(result) + "\n", "")

    monkeypatch.setattr(perf_against.subprocess, "run", run)
    monkeypatch.setattr(perf_against, "extract", lambda rev, into: "f" * 40)
    monkeypatch.setattr(perf_against.Path, "is_relative_to", lambda self, other: True)
    out = perf_against.main(["HEAD", "--decisions", "1", "--rounds", "1", "--pairs", "2", "--cold"])
    assert len(seen) == 4 and len(set(seen)) == 4
    assert not any(os.path.exists(c) for c in seen)
    assert [p["start_ratio"] for p in out["pairs"]] == [2.0, 2.0]
    assert out["start_median"] == 2.0
    assert [round(p["ratio"], 6) for p in out["pairs"]] == [0.5, 0.75]
    printed = capsys.readouterr().out
    assert "start-up ratio median 2.00x [2.00, 2.00]" in printed


def test_the_revisions_process_loads_its_own_assets_not_this_checkouts(tmp_path):
    perf_against.extract("HEAD", tmp_path)
    result = perf_against.measure(tmp_path, 1, 1)
    assets = [f for f in result["files"] if "/assets/" in f]
    assert assets and all(f.startswith(str(tmp_path)) for f in assets)
    assert all(f.startswith(str(tmp_path)) for f in result["files"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["no-such-revision"], "REV must be a commit of this checkout's history"),
        (["HEAD", "--pairs", "0"], "--pairs must be >= 1, got 0"),
        (["HEAD", "--decisions", "-1"], "--decisions must be >= 1, got -1"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        perf_against.main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_outside_a_git_checkout_it_says_so(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(perf_against, "ROOT", tmp_path)
    with pytest.raises(SystemExit) as exit_:
        perf_against.main(["HEAD"])
    assert exit_.value.code == 2
    assert "needs a git checkout of ttc-gym" in capsys.readouterr().err


def _tar(members: dict[str, bytes]) -> bytes:
    import io
    import tarfile

    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        for name, data in members.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return buf.getvalue()


@pytest.mark.parametrize("has_filter", [True, False])
def test_extracting_keeps_every_member_inside_with_or_without_pythons_data_filter(
    has_filter, tmp_path, monkeypatch
):
    """Python before 3.11.4 (and 3.10 before 3.10.12) has no extraction filters: the same
    archive unpacks the same, and a member that would land outside is refused, before
    anything is written, either way."""
    import io
    import tarfile

    if not has_filter:
        monkeypatch.delattr(tarfile, "data_filter", raising=False)
    elif not hasattr(tarfile, "data_filter"):
        pytest.skip("this Python has no extraction filters")
    good = _tar({"ttc_gym/__init__.py": b"x = 1\n", "README.md": b"hi\n"})
    with tarfile.open(fileobj=io.BytesIO(good)) as tar:
        perf_against._extract_data(tar, tmp_path / "ok")
    assert (tmp_path / "ok" / "ttc_gym" / "__init__.py").read_text() == "x = 1\n"
    for bad in ("../evil.py", "/tmp/evil.py"):
        archive = _tar({"fine.py": b"", bad: b"evil"})
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar, pytest.raises(tarfile.TarError):
            perf_against._extract_data(tar, tmp_path / "bad")
        assert not (tmp_path / "evil.py").exists() and not (tmp_path / "bad" / "fine.py").exists()
