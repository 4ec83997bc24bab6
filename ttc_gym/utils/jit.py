"""Numba's ``njit`` as the project's compiled kernels use it (``ttc_gym.sim.kernels``,
``ttc_gym.sim.compiled_sets``, ``ttc_gym.humans.kernels``).

A kernel compiles at its first call and its machine code is cached beside its module
(``__pycache__``), or in Numba's user cache or ``NUMBA_CACHE_DIR`` where that is not
writable, so that a later process loads it instead of compiling; a change to any kernel file
(:data:`KERNEL_FILES`) compiles every kernel again. With no writable place at all
(a read-only installation and home), the kernels compile in every process instead of failing
at import. ``error_model="numpy"``: a division by zero gives inf or NaN, as NumPy's does, instead
of raising.

A kernel that takes many arrays pays for each at every call (Numba checks and unboxes each
argument: about 0.09 us an array, 4 us for the 40 of the cell's tick), so a kernel called at
100 Hz with arrays that stay the same for the life of their owner takes them as one
:func:`array_table` instead (0.2 us), and views them inside with :func:`f8_1` ... :func:`i8_2`.
The owner keeps the arrays alive and in place for as long as it calls the kernel with the
table (a view of an array does not keep it: nothing in the table does)."""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
from pathlib import Path
from types import FunctionType

import numba
import numpy as np
from numba import types
from numba.core import caching
from numba.extending import intrinsic

__all__ = [
    "KERNEL_FILES", "array_table", "f8_1", "f8_2", "f8_3", "i8_1", "i8_2", "njit", "specialize",
]  # fmt: skip

_PACKAGE = Path(__file__).resolve().parents[1]
KERNEL_FILES: tuple[Path, ...] = tuple(
    _PACKAGE / name
    for name in (
        "sim/kernels.py",
        "sim/compiled_sets.py",
        "sim/compiled_tick.py",
        "sim/mjc.py",
        "humans/kernels.py",
        "envs/tick_loop.py",
        "utils/jit.py",
    )
)
"""The files of the compiled kernels (and of the MuJoCo functions they call). A cached kernel
is stale when any of them changed: it holds the machine code of every kernel it calls, from
whichever file, and Numba checks only the kernel's own file (numba/numba#8396, not merged), so
the cache of a kernel in one file kept the old code of a kernel it calls from another."""


@functools.cache
def _file_hash(path: str, mtime: float, size: int) -> bytes:
    return hashlib.sha256(Path(path).read_bytes()).digest()  # keyed on its mtime and size


def _kernels_stamp() -> bytes:
    """A hash of every file of :data:`KERNEL_FILES`."""
    h = hashlib.sha256()
    for path in KERNEL_FILES:
        st = os.stat(path)
        h.update(_file_hash(str(path), st.st_mtime, st.st_size))
    return h.digest()


def _locator(name: str):
    """Numba's locator class of this name (the names lost their underscore in Numba 0.66)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


class _Stamped:
    """A cache locator whose stamp is its file's and every kernel file's (:data:`KERNEL_FILES`):
    a change to any of them compiles every kernel again."""

    def get_source_stamp(self):
        return (super().get_source_stamp(), _kernels_stamp())


class _UserProvided(_Stamped, _locator("UserProvidedCacheLocator")):
    pass


class _InTree(_Stamped, _locator("InTreeCacheLocator")):
    pass


class _UserWide(_Stamped, _locator("UserWideCacheLocator")):
    pass


class _Impl(caching.CompileResultCacheImpl):
    _locator_classes = (_UserProvided, _InTree, _UserWide)  # Numba's order, stamped


class _KernelCache(caching.FunctionCache):
    """Numba's function cache, with the stamped locators."""

    _impl_class = _Impl


def njit(fn):
    """``numba.njit``, cached where Numba finds a writable place for its cache (stamped with
    every kernel file: :data:`KERNEL_FILES`)."""
    dispatcher = numba.njit(nogil=True, error_model="numpy")(fn)
    # what numba.njit(cache=True) does, stamped; where no locator finds a writable place
    # ("cannot cache function ...: no locator available") it compiles in every process
    with contextlib.suppress(RuntimeError):
        dispatcher._cache = _KernelCache(fn)
    return dispatcher


def specialize(fn, name: str, doc: str, **constants):
    """:func:`njit` of a copy of the plain function ``fn`` in which the module globals named
    in ``constants`` are those values (Numba takes globals as compile-time constants, so each
    copy calls its own kernels directly), named ``name`` so that Numba caches each copy in
    files of its own. One source for entries that differ only in what they call (a kernel
    that took the callee as an argument would not be found in Numba's cache by another
    process). Call it once the module's globals that ``fn`` uses are all defined."""
    copy = FunctionType(fn.__code__, {**fn.__globals__, **constants}, name, fn.__defaults__)
    copy.__qualname__, copy.__module__, copy.__doc__ = name, fn.__module__, doc
    return njit(copy)


def array_table(*arrays: np.ndarray) -> np.ndarray:
    """The arrays' addresses and shapes, one row each (address, then up to three lengths,
    padded with 1), int64 (n, 4): what :func:`f8_1` ... :func:`i8_2` view. Each must be a
    C-contiguous float64 or int64 array of at most three dimensions."""
    table = np.ones((len(arrays), 4), dtype=np.int64)
    for k, a in enumerate(arrays):
        if not (
            type(a) is np.ndarray
            and a.dtype in (np.float64, np.int64)
            and a.flags.c_contiguous
            and 1 <= a.ndim <= 3
        ):
            got = (
                f"a {a.dtype} array of shape {a.shape}"
                + ("" if a.flags.c_contiguous else ", not C-contiguous")
                if isinstance(a, np.ndarray)
                else f"a {type(a).__name__}"
            )
            raise ValueError(
                f"array {k} must be a C-contiguous float64 or int64 array of 1-3 dimensions, "
                f"got {got}"
            )
        table[k, 0] = a.ctypes.data
        table[k, 1 : 1 + a.ndim] = a.shape
    return table


def _pointer_to(dtype):
    @intrinsic
    def pointer(typingctx, address):
        if not isinstance(address, types.Integer):
            return None
        sig = types.CPointer(dtype)(address)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return sig, codegen

    return pointer


_f8_at = _pointer_to(types.float64)
_i8_at = _pointer_to(types.int64)


def _accessor(result):
    """An accessor compiled for its one signature (the table, an int64 row) and closed to
    others: a call with a constant row would otherwise compile a version for each constant
    (Numba's literal ints), about 0.1 s each in every kernel's first compilation."""

    def compiled(fn):
        dispatcher = njit(fn)
        dispatcher.compile(result(types.int64[:, ::1], types.int64))
        dispatcher.disable_compile()
        return dispatcher

    return compiled


@_accessor(types.float64[::1])
def f8_1(table, k):
    """Row ``k`` of an :func:`array_table` as the float64 array of one dimension it is."""
    return numba.carray(_f8_at(table[k, 0]), (table[k, 1],))


@_accessor(types.float64[:, ::1])
def f8_2(table, k):
    """Row ``k`` as a float64 array of two dimensions."""
    return numba.carray(_f8_at(table[k, 0]), (table[k, 1], table[k, 2]))


@_accessor(types.float64[:, :, ::1])
def f8_3(table, k):
    """Row ``k`` as a float64 array of three dimensions."""
    return numba.carray(_f8_at(table[k, 0]), (table[k, 1], table[k, 2], table[k, 3]))


@_accessor(types.int64[::1])
def i8_1(table, k):
    """Row ``k`` as an int64 array of one dimension."""
    return numba.carray(_i8_at(table[k, 0]), (table[k, 1],))


@_accessor(types.int64[:, ::1])
def i8_2(table, k):
    """Row ``k`` as an int64 array of two dimensions."""
    return numba.carray(_i8_at(table[k, 0]), (table[k, 1], table[k, 2]))
