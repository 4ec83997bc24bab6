"""render_cell writes a non-blank PNG of the staged cell, or exits 2 without a file."""

import subprocess
import sys
from pathlib import Path

import matplotlib.image
from ttc_gym.benchmarks import render_cell

ROOT = Path(__file__).parents[2]


def test_writes_a_png_of_the_cell(tmp_path):
    out = render_cell.main(["--out", str(tmp_path / "cell.png"), "--width", "96", "--height", "72"])
    image = matplotlib.image.imread(out)
    assert image.shape[:2] == (72, 96) and image.std() > 0.05
    assert not list(tmp_path.glob(".*.tmp"))


def test_refuses_a_size_beyond_the_offscreen_buffer(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "ttc_gym.benchmarks.render_cell",
            "--out",
            str(tmp_path / "x.png"),
            "--width",
            "4000",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "--width" in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_writes_an_mp4_of_an_episode(tmp_path, capsys):
    import imageio.v2 as imageio

    out = tmp_path / "episode.mp4"
    args = ["--out", str(out), "--width", "64", "--height", "48", "--seconds", "3", "--fps", "10"]
    render_cell.main([*args, "--seed", "2"])
    assert "30 frames" in capsys.readouterr().out
    reader = imageio.get_reader(out)
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == 30 and frames[0].shape == (48, 64, 3)
    assert frames[0].std() > 5 and abs(frames[-1].astype(float) - frames[0]).mean() > 0.5  # moved
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode.mp4"]


def test_refuses_an_unknown_format_or_an_odd_mp4_size(tmp_path):
    for extra, needle in (
        (["--out", str(tmp_path / "x.gif")], "--out must end in .png"),
        (["--out", str(tmp_path / "x.mp4"), "--width", "65"], "even --width"),
        (["--out", str(tmp_path / "x.mp4"), "--human", "robot"], "human must be"),
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "ttc_gym.benchmarks.render_cell", *extra, "--seconds", "1"],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 2 and needle in proc.stderr and proc.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
