"""The array table (ttc_gym.utils.jit): a kernel views the very arrays the table names, with
their shapes, and writes through to them; anything else is refused by name."""

import numpy as np
import pytest

from ttc_gym.utils.jit import array_table, f8_1, f8_2, f8_3, i8_1, i8_2, njit, specialize


@njit
def _touch(table):
    """Reads each row as what it is, writes one number into each float row."""
    a, b, c = f8_1(table, 0), f8_2(table, 1), f8_3(table, 2)
    i, j = i8_1(table, 3), i8_2(table, 4)
    a[-1] += 1.0
    b[1, 2] = -b[1, 2]
    c[1, 0, 3] = 7.5
    return a.shape[0], b.shape[0] * 10 + b.shape[1], c.shape[2], i.sum(), j[1, 0]


_GIVEN = None  # each specialized copy's own


def _twice_the_callee(x):
    return 2.0 * _GIVEN(x)


@njit
def _plus_one(x):
    return x + 1.0


@njit
def _squared(x):
    return x * x


def test_specialized_copies_call_their_own_kernels_and_are_named_so():
    """One source, two entries: each calls the kernel it was given (not the module's global),
    and carries its own name (its own cache files) and docstring; the source is untouched."""
    up = specialize(_twice_the_callee, "twice_plus_one", "2 (x + 1).", _GIVEN=_plus_one)
    sq = specialize(_twice_the_callee, "twice_squared", "2 x^2.", _GIVEN=_squared)
    assert up(3.0) == 8.0 and sq(3.0) == 18.0
    assert (up.py_func.__name__, up.py_func.__qualname__, up.__doc__) == (
        "twice_plus_one",
        "twice_plus_one",
        "2 (x + 1).",
    )
    assert sq.py_func.__qualname__ == "twice_squared" and _GIVEN is None


def test_a_kernel_views_and_writes_the_arrays_the_table_names():
    a = np.arange(4.0)
    b = np.arange(6.0).reshape(2, 3)
    c = np.zeros((2, 3, 4))
    i = np.arange(5, dtype=np.int64)
    j = np.array([[1, 2], [30, 4]], dtype=np.int64)
    table = array_table(a, b, c, i, j)
    assert table.shape == (5, 4) and table.dtype == np.int64
    assert table[:, 0].tolist() == [x.ctypes.data for x in (a, b, c, i, j)]
    assert table[1, 1:].tolist() == [2, 3, 1]  # the shape, padded with 1
    assert _touch(table) == (4, 23, 4, 10, 30)
    assert a.tolist() == [0.0, 1.0, 2.0, 4.0]
    assert b[1, 2] == -5.0 and b[0].tolist() == [0.0, 1.0, 2.0]
    assert c[1, 0, 3] == 7.5 and c.sum() == 7.5
    _touch(table)  # the same memory again: the table holds addresses, not copies
    assert a[-1] == 5.0 and b[1, 2] == 5.0


def test_each_accessor_has_one_compiled_version_whatever_rows_its_callers_name():
    """A kernel that names rows by constants (as ``_touch`` does, and the cell's kernels) must
    not compile a version of an accessor for each constant: they are compiled once, for an
    int64 row, and closed (about 0.1 s a version in a cold compilation)."""
    table = array_table(np.zeros(4), np.zeros((2, 3)), np.zeros((2, 3, 4)),
                        np.zeros(5, dtype=np.int64), np.zeros((2, 2), dtype=np.int64))  # fmt: skip
    _touch(table)
    assert f8_2(table, np.int32(1)).shape == (2, 3)  # from Python too, the row made int64
    for accessor in (f8_1, f8_2, f8_3, i8_1, i8_2):
        assert [str(t) for t in accessor.overloads] == [
            "(Array(int64, 2, 'C', False, aligned=True), int64)"
        ], accessor.py_func.__name__


@pytest.mark.parametrize(
    "bad, what",
    [
        (np.arange(6.0).reshape(2, 3)[:, 1], "a float64 array of shape (2,), not C-contiguous"),
        (np.zeros(3, dtype=np.float32), "a float32 array of shape (3,)"),
        (np.zeros((1, 1, 1, 1)), "a float64 array of shape (1, 1, 1, 1)"),
        (np.zeros(()), "a float64 array of shape ()"),
        ([1.0, 2.0], "a list"),
    ],
)
def test_what_a_table_cannot_hold_is_refused_by_its_position(bad, what):
    with pytest.raises(ValueError) as exc:
        array_table(np.zeros(2), bad)
    msg = str(exc.value)
    assert msg.startswith("array 1 must be a C-contiguous float64 or int64 array")
    assert msg.endswith(f"got {what}")


def test_every_file_with_kernels_is_stamped():
    """Every module of the package that defines a compiled kernel or declares a MuJoCo
    function for one is in KERNEL_FILES (a kernel file left out would let its callers' caches
    go stale), and every file listed exists."""
    from pathlib import Path

    import ttc_gym
    from ttc_gym.utils.jit import KERNEL_FILES

    root = Path(ttc_gym.__file__).parent
    marks = ("@njit", "@_jit", "ExternalFunction(")
    with_kernels = {
        p.resolve()
        for p in root.rglob("*.py")
        if any(m in p.read_text() for m in marks) and p.name != "__init__.py"
    }
    assert with_kernels and with_kernels <= {p.resolve() for p in KERNEL_FILES}
    assert all(p.is_file() for p in KERNEL_FILES)


_CALLER = """
from ttc_gym.utils.jit import njit
from callee import g

@njit
def f(x):
    return g(x) * 10
"""
_CALLEE = """
from ttc_gym.utils.jit import njit

@njit
def g(x):
    return x + {step}
"""
_RUN = """
import sys
from pathlib import Path
import ttc_gym.utils.jit as jit
here = Path(sys.argv[1])
jit.KERNEL_FILES = (here / "caller.py", here / "callee.py")
sys.path.insert(0, str(here))
import caller
print(caller.f(1), sum(caller.f.stats.cache_hits.values()))
"""


def test_a_change_to_a_kernel_another_calls_compiles_the_caller_again(tmp_path):
    """A cached kernel holds the code of the kernels it calls. Numba checks only the cached
    kernel's own file, so the caller's cache would keep the old callee (numba/numba#8396); the
    project's stamp covers every kernel file: after the callee changes, the caller is compiled
    again and gives the new result, and an unchanged file set is loaded from the cache."""
    import os
    import subprocess
    import sys

    (tmp_path / "caller.py").write_text(_CALLER)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run():
        proc = subprocess.run(
            [sys.executable, "-c", _RUN, str(tmp_path)], env=env, capture_output=True,
            text=True, timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        value, hits = proc.stdout.split()
        return int(value), int(hits)

    (tmp_path / "callee.py").write_text(_CALLEE.format(step=1))
    assert run() == (20, 0)  # compiled, and cached
    assert run() == (20, 1)  # loaded from the cache
    (tmp_path / "callee.py").write_text(_CALLEE.format(step=2))
    assert run() == (30, 0)  # the callee changed: compiled again, with the new callee
    assert run() == (30, 1)
