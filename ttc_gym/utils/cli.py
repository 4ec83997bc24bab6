"""Small I/O helpers for the benchmark scripts: whole files or none, one-line fatal errors."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import NoReturn


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename, so a
    reader (or an interrupted run) never sees half a file."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_outputs(out: Path, files: dict[str, str | bytes]) -> None:
    """Make the folder ``out`` and write each of ``files`` (name: text or bytes) into it with
    :func:`atomic_write_bytes`; a folder that cannot be made or written ends the run with a
    one-line error naming ``--out``."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            atomic_write_bytes(out / name, data.encode() if isinstance(data, str) else data)
    except OSError as exc:
        fail(f"cannot write into --out {out}: {exc}")


def fail(message: str) -> NoReturn:
    """End a command-line run with a one-line error and exit code 2."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


def check_int_range(option: str, value: int | None, lo: int, hi: int) -> None:
    """:func:`fail` unless ``value`` (None: the option was not given) is from ``lo`` to
    ``hi``: one message for every command's integer options with a range."""
    if value is not None and not lo <= value <= hi:
        fail(f"{option} must be an integer from {lo} to {hi}, got {value}")


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``error: ...``, exit code 2), like
    :func:`fail`'s, instead of the usage line and the error."""

    def error(self, message: str) -> NoReturn:
        fail(f"{message} (see '{self.prog} --help')")


def compare_files(paths, out: Path, name: str, what: str, keys: set, compare) -> str:
    """``--compare BEFORE AFTER`` of a benchmark: read the two JSON documents (each must be an
    object holding ``keys``, else a one-line error that calls it no ``what``), write
    ``compare(before, after)`` whole into ``out/name`` and print it; returns the text."""
    import json

    docs = []
    for path in paths:
        try:
            doc = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            fail(f"--compare: cannot read {path} ({type(exc).__name__}: {exc})")
        if not isinstance(doc, dict) or not keys <= doc.keys():
            need = " and ".join(repr(k) for k in sorted(keys))
            fail(f"--compare: {path} is not a {what} (no {need})")
        docs.append(doc)
    text = compare(*docs)
    write_outputs(out, {name: text})
    sys.stdout.write(text)
    return text
