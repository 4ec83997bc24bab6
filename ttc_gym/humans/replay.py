"""Replay of a recorded hand: a timestamped CSV of positions (a hand tracker's log, say at 100 Hz).

The file has a header and the columns ``t_s, x_m, y_m, z_m`` (others are ignored): time in s,
strictly increasing, and the hand's centre in the cell's frame in m, all finite. Between samples
the position is interpolated linearly and the velocity is that segment's slope; before the first
sample and after the last the hand holds still (or, with ``loop=True``, the recording starts
over). A malformed file raises :class:`ValueError` naming the file, the row and what is wrong.
The replayed hand fills nothing; after a stop it resumes per its :class:`~.base.ResumePolicy`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.base import HumanModel, HumanStep, ResumePolicy, WorldView
from ttc_gym.utils.resources import data_path

__all__ = ["Replay", "load_hand_csv"]

COLUMNS = ("t_s", "x_m", "y_m", "z_m")
SAMPLE = data_path("ttc_gym.assets", "hand_replay_sample.csv")
"""A 20 s recording of the co-worker at 100 Hz, shipped as an example."""


def load_hand_csv(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Times (n,) in s and positions (n, 3) in m from a hand CSV (module docstring)."""
    path = Path(path)
    try:
        # utf-8-sig: a byte-order mark (as spreadsheet programs write) is read, not a column name
        with path.open(newline="", encoding="utf-8-sig") as f:
            rows = _read_rows(path, csv.DictReader(f))
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"cannot read hand CSV {path}: it is not UTF-8 text (byte {exc.start}: "
            f"{exc.object[exc.start : exc.start + 4]!r}); save it as UTF-8 (or ASCII)"
        ) from None
    except OSError as exc:
        raise ValueError(f"cannot read hand CSV {path}: {exc}") from None
    if len(rows) < 2:
        raise ValueError(f"{path}: needs at least 2 samples, got {len(rows)}")
    data = np.array(rows)
    return data[:, 0], data[:, 1:]


def _read_rows(path: Path, reader: csv.DictReader) -> list[list[float]]:
    """The rows as [t, x, y, z]; errors name the file's line (blank lines counted)."""
    header = reader.fieldnames or []
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise ValueError(
            f"{path}: missing column(s) {missing}; the header must have "
            f"{list(COLUMNS)}, got {header}"
        )
    rows: list[list[float]] = []
    for row in reader:
        line = reader.line_num  # the file's line, blank lines included (DictReader skips them)
        try:
            values = [float(row[c]) for c in COLUMNS]
        except (TypeError, ValueError):
            raise ValueError(
                f"{path}: line {line}: {[row.get(c) for c in COLUMNS]} are not all numbers"
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"{path}: line {line}: values must be finite, got {values}")
        if rows and values[0] <= rows[-1][0]:
            raise ValueError(
                f"{path}: line {line}: time must increase strictly, "
                f"got {values[0]} after {rows[-1][0]}"
            )
        rows.append(values)
    return rows


class Replay(HumanModel):
    """A recorded hand (module docstring).

    Args:
        path: the CSV (default: the shipped sample).
        loop: start over at the end of the recording.
        time_offset_s: recording time at the episode's start, s.
        resume: the resume policy.
    """

    def __init__(
        self,
        path: str | Path = SAMPLE,
        loop: bool = False,
        time_offset_s: float = 0.0,
        resume: ResumePolicy | None = None,
    ):
        super().__init__(resume)
        self.path = Path(path)
        self.times, self.positions = load_hand_csv(self.path)
        self.slopes = np.diff(self.positions, axis=0) / np.diff(self.times)[:, None]
        self.loop, self.time_offset_s = bool(loop), float(time_offset_s)

    def _reset(self) -> NDArray[np.float64]:
        self.t = self.time_offset_s
        return self.at(self.t)[0]

    def at(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Position (m) and velocity (m/s) at recording time ``t`` (s)."""
        t0, t1 = self.times[0], self.times[-1]
        if self.loop and t > t1:
            t = t0 + (t - t0) % (t1 - t0)
        if t <= t0:
            return self.positions[0].copy(), np.zeros(3)
        if t >= t1:
            return self.positions[-1].copy(), np.zeros(3)
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        p = self.positions[k] + self.slopes[k] * (t - self.times[k])
        return p, self.slopes[k].copy()

    def step(self, world: WorldView) -> HumanStep:
        p, v = self.at(self.t)
        self.t += self.dt_s
        return HumanStep(p, v, -1, self.wants_resume(world))
