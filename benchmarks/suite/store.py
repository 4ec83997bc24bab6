"""``episodes.csv``: the suite's rows on disk, appended as units finish, read back to resume.

Each finished unit's row is appended and flushed at once, so an interrupted run (Ctrl-C, a
crash, a lost machine) keeps every episode that finished; a rerun reads them back and skips
their units. A torn last line (the process died while writing it) is dropped on reading, with
the file rewritten whole. At the end of a run the file is rewritten whole, in unit order.

Floats are written with ``repr``, which reads back to the same double: rows compare exactly.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from ttc_gym.benchmarks.suite.units import COLUMNS

from ttc_gym.utils.cli import atomic_write_text

__all__ = ["EpisodeStore", "StoreError"]

NAMES = tuple(name for name, _ in COLUMNS)
_KINDS = dict(COLUMNS)


class StoreError(ValueError):
    """The file is not an episodes.csv of this version of the suite."""


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


def _parse(name: str, text: str):
    kind = _KINDS[name]
    if kind == "str":
        return text
    if kind == "int":
        return int(text)
    if kind == "bool":
        if text not in ("True", "False"):
            raise ValueError(f"{name}: {text!r} is not True or False")
        return text == "True"
    if kind == "float?" and text == "":
        return None
    return float(text)


def _line(row: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(_cell(row[n]) for n in NAMES)
    return buf.getvalue()


def _with_empty_params(lines: list[str]) -> str:
    """An episodes.csv without the ``params`` column, with it (empty) at the end of each row;
    a torn last line stays torn, for :meth:`EpisodeStore.load` to drop."""
    out = [lines[0].rstrip("\n") + ",params\n"]
    for line in lines[1:]:
        out.append(line[:-1] + ",\n" if line.endswith("\n") else line)
    return "".join(out)


class EpisodeStore:
    """The rows of one output folder's ``episodes.csv``, keyed by unit."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.rows: dict[str, dict] = {}
        self._file = None

    def load(self) -> dict[str, dict]:
        """Read the rows already on disk (none if there is no file)."""
        if not self.path.exists():
            return self.rows
        text = self.path.read_text()
        lines = text.splitlines(keepends=True)
        header = next(csv.reader(lines[:1]), None)
        if header is None:
            return self.rows
        if tuple(header) == NAMES[:-1] and NAMES[-1] == "params":
            # a file from before sweeps: its rows are at the defaults; read it as such, and
            # rewrite it with the column, so that what is appended next fits the header
            text = _with_empty_params(lines)
            atomic_write_text(self.path, text)
            lines = text.splitlines(keepends=True)
            header = NAMES
        if tuple(header) != NAMES:
            raise StoreError(
                f"{self.path} has the columns {header}, not those of this suite ({list(NAMES)}); "
                "use another --out folder"
            )
        good = [lines[0]]
        for number, line in enumerate(lines[1:], start=2):
            try:
                cells = next(csv.reader([line]))
                if len(cells) != len(NAMES) or not line.endswith("\n"):
                    raise ValueError(f"{len(cells)} cells")
                row = {n: _parse(n, c) for n, c in zip(NAMES, cells, strict=True)}
            except (ValueError, StopIteration) as exc:
                if number == len(lines):  # a torn last line: that unit did not finish
                    atomic_write_text(self.path, "".join(good))
                    break
                raise StoreError(f"{self.path} line {number} is not a row: {exc}") from None
            self.rows[row["unit"]] = row
            good.append(line)
        return self.rows

    def append(self, row: dict) -> None:
        """Add a finished unit's row, on disk at once."""
        if self._file is None:
            new = not self.path.exists() or self.path.stat().st_size == 0
            self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 (kept open)
            if new:
                self._file.write(",".join(NAMES) + "\n")
        self._file.write(_line(row))
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows[row["unit"]] = row

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def finalize(self, order: list[str]) -> None:
        """Rewrite the file whole: the units of ``order`` first, in that order, then any other
        rows it held (from other runs into the same folder), sorted by unit."""
        self.close()
        first = [k for k in order if k in self.rows]
        rest = sorted(set(self.rows) - set(first))
        text = ",".join(NAMES) + "\n" + "".join(_line(self.rows[k]) for k in first + rest)
        atomic_write_text(self.path, text)
