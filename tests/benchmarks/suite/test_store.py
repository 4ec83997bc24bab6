"""episodes.csv: exact round trips, torn lines, foreign files, the final order."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ttc_gym.benchmarks.suite.store import NAMES, EpisodeStore, StoreError
from ttc_gym.benchmarks.suite.units import COLUMNS


def _row(i: int, x: float = 0.1, done: float | None = 42.5) -> dict:
    row = {}
    for name, kind in COLUMNS:
        row[name] = {"str": f"{name}{i}", "int": i, "float": x * (i + 1), "bool": i % 2 == 0}.get(
            kind, done
        )
    row["unit"] = f"u{i}"
    return row


floats = st.floats(allow_nan=False, allow_infinity=True, width=64)


@settings(max_examples=40, deadline=None)
@given(xs=st.lists(floats, min_size=1, max_size=5), done=st.none() | floats)
def test_rows_read_back_exactly(tmp_path_factory, xs, done):
    path = tmp_path_factory.mktemp("s") / "episodes.csv"
    store = EpisodeStore(path)
    rows = [_row(i, x, done) for i, x in enumerate(xs)]
    for r in rows:
        store.append(r)
    store.close()
    back = EpisodeStore(path).load()
    assert list(back.values()) == rows
    assert all(
        math.copysign(1, a["return"]) == math.copysign(1, b["return"])
        for a, b in zip(back.values(), rows, strict=True)
    )


def _written(path, n: int):
    store = EpisodeStore(path)
    for i in range(n):
        store.append(_row(i))
    store.close()
    return path


def test_a_torn_last_line_is_dropped_and_the_file_repaired(tmp_path):
    path = _written(tmp_path / "episodes.csv", 3)
    text = path.read_text()
    path.write_text(text[: len(text) - 9])  # the process died writing the third row
    back = EpisodeStore(path).load()
    assert list(back) == ["u0", "u1"]
    assert path.read_text().count("\n") == 3  # header and two whole rows
    again = EpisodeStore(path)
    again.load()
    again.append(_row(2))
    again.close()
    assert list(EpisodeStore(path).load()) == ["u0", "u1", "u2"]


def test_a_bad_line_in_the_middle_or_a_foreign_header_is_an_error(tmp_path):
    path = _written(tmp_path / "episodes.csv", 3)
    lines = path.read_text().splitlines(keepends=True)
    lines[2] = "garbage\n"
    path.write_text("".join(lines))
    with pytest.raises(StoreError, match="line 3 is not a row"):
        EpisodeStore(path).load()
    path.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(StoreError, match="use another --out folder"):
        EpisodeStore(path).load()


def test_finalize_writes_the_units_in_order_then_the_others(tmp_path):
    path = tmp_path / "episodes.csv"
    store = EpisodeStore(path)
    for i in (3, 0, 2, 1):
        store.append(_row(i))
    store.finalize(["u2", "u0", "u9"])
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(NAMES)
    assert [line.split(",")[0] for line in lines[1:]] == ["u2", "u0", "u1", "u3"]
    assert not list(tmp_path.glob(".*.tmp"))
