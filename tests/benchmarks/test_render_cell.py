"""benchmarks.render_cell writes a non-blank PNG of the staged cell, or exits 2 without a file."""

import subprocess
import sys
from pathlib import Path

import matplotlib.image

from benchmarks import render_cell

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
            "benchmarks.render_cell",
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
