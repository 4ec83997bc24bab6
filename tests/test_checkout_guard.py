"""The run's guard against tests that write into the checkout (tests/conftest.py): what it
reads of a checkout, on a git repository made here."""

import subprocess

from tests.conftest import ROOT, checkout_state


def _git(root, *args):
    subprocess.run(
        ["git", "-C", str(root), "-c", "user.name=t", "-c", "user.email=t@t", *args],
        check=True, capture_output=True,
    )  # fmt: skip


def test_it_sees_a_new_file_and_a_changed_one_but_not_an_ignored_one(tmp_path):
    (tmp_path / "tracked.txt").write_text("a\n")
    (tmp_path / ".gitignore").write_text("cache/\n")
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", "-A")
    _git(tmp_path, "commit", "-q", "-m", "start")
    before = checkout_state(tmp_path)
    assert before == set()
    (tmp_path / "MUJOCO_LOG.TXT").write_text("ERROR\n")
    (tmp_path / "tracked.txt").write_text("b\n")
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "kernel.nbc").write_text("")
    assert checkout_state(tmp_path) - before == {"?? MUJOCO_LOG.TXT", " M tracked.txt"}


def test_outside_a_git_checkout_there_is_nothing_to_compare(tmp_path, monkeypatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))  # no repository above it
    (tmp_path / "plain").mkdir()
    assert checkout_state(tmp_path / "plain") is None
    assert checkout_state(tmp_path / "nowhere") is None
    if (ROOT / ".git").exists():  # a clone: the run's own checkout is one
        assert isinstance(checkout_state(ROOT), set)
