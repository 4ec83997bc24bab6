"""The ttc-gym command line: help, dispatch to the modules, one-line errors with exit code 2."""

import subprocess
import sys
from pathlib import Path

from ttc_gym.benchmarks import cli

ROOT = Path(__file__).parents[2]


def test_help_lists_every_command(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for key in cli.COMMANDS:
        assert "ttc-gym " + " ".join(key) in out


def test_dispatches_with_the_remaining_arguments(tmp_path):
    assert (
        cli.main(
            [
                "paper",
                "eval1",
                "--runs",
                "5",
                "--loop-runs",
                "1",
                "--no-figures",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    assert (tmp_path / "paper_eval1.json").is_file()


def test_unknown_command_and_missing_subcommand_exit_2(capsys):
    assert cli.main(["bake"]) == 2
    assert "unknown command 'bake'" in capsys.readouterr().err
    assert cli.main(["paper"]) == 2
    assert "eval1" in capsys.readouterr().err


def test_the_console_script_is_installed():
    exe = Path(sys.executable).parent / "ttc-gym"
    proc = subprocess.run([str(exe), "perf", "nope"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ")


def test_a_bad_option_of_a_benchmark_command_is_one_line_and_exit_2(capsys):
    for argv in (["paper", "eval1", "--runs", "abc"], ["render", "--camera", "moon"]):
        try:
            cli.main(argv)
        except SystemExit as exit_:
            assert exit_.code == 2
        else:
            raise AssertionError(f"{argv} did not exit")
        err = capsys.readouterr().err
        assert err.startswith("error: argument ") and err.count("\n") == 1, err


def test_a_missing_extra_is_named_in_one_line(capsys, monkeypatch):
    """Installed without the bench extra, 'ttc-gym bench' says which extra to install."""
    import importlib

    real = importlib.import_module

    def without_tqdm(name, *args):
        if name == "ttc_gym.benchmarks.bench":
            raise ModuleNotFoundError("No module named 'tqdm'", name="tqdm")
        return real(name, *args)

    monkeypatch.setattr(importlib, "import_module", without_tqdm)
    assert cli.main(["bench", "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'ttc-gym bench' needs the 'bench' extra" in err
    assert "pip install 'ttc-gym[bench]'" in err


def test_a_reader_that_goes_away_gets_no_traceback():
    """``ttc-gym --help | head``: the pipe is closed before the command writes."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    script = shutil.which("ttc-gym", path=str(Path(sys.executable).parent))
    proc = subprocess.Popen(
        [script, "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    proc.stdout.close()  # the reader is gone before the interpreter has even started
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 141 and "Traceback" not in err, err


def test_stress_is_dispatched_and_refuses_a_bad_argument_in_one_line(capsys, tmp_path):
    import pytest

    with pytest.raises(SystemExit) as exc:
        cli.main(["stress", "--episodes", "0", "--out", str(tmp_path / "out")])
    assert exc.value.code == 2 and "--episodes must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
