"""A small Mamdani fuzzy inference engine, as data: trapezoidal sets, rules of AND-ed
antecedents, max aggregation and the exact centroid of the clipped output; a vectorised path
for batches and a compiled straight-line path for one input (a 100 Hz control loop).
The Fuzzy ISO system built on it is in :mod:`ttc_gym.safety.fuzzy`.

The single path never builds the aggregate. The aggregate's integral against a weight w is
sum_m w_m max_j min(mu_jm, s_j); cutting it at the sorted strengths s_(1) >= s_(2) >= ...
gives sum_k [G_k(s_(k)) - G_k(s_(k+1))] with G_k(t) = sum_m w_m min(M_km, t), M_km the largest
membership at sample m among the k strongest terms (the level sets of a max of clipped sets).
Each G_k is a prefix sum over its sorted M_k, read with one bisection: a few operations per
firing term instead of a pass over the sampled universe. It is the same integral as the batch
path's, summed in another order (they agree to about 1e-15)."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks

__all__ = [
    "MIN_STRENGTH",
    "FlatMamdani",
    "FuzzyRule",
    "FuzzyVariable",
    "MamdaniSystem",
    "Trapezoid",
]

MIN_STRENGTH = 1e-300
"""A rule that fires weaker than this does not fire, on both paths: its clipped set times the
centroid's weights would underflow into subnormal floats, which keep too few bits for the two
paths' sums (in different orders) to agree, and a degree of 1e-300 means nothing anyway."""


@dataclass(frozen=True)
class Trapezoid:
    """Membership 0 up to ``a``, rising linearly to 1 at ``b``, 1 up to ``c``, falling to 0 at
    ``d``. A triangle has b == c; a left shoulder has a == b == -inf, a right one c == d == inf;
    a == b (or c == d) finite is a vertical edge."""

    a: float
    b: float
    c: float
    d: float

    def __post_init__(self) -> None:
        for name in "abcd":
            _checks.real(name, getattr(self, name), "a number (+-inf for a shoulder)")
        a, b, c, d = self.a, self.b, self.c, self.d
        if any(math.isnan(x) for x in (a, b, c, d)) or not (a <= b <= c <= d):
            raise ValueError(f"Trapezoid needs a <= b <= c <= d (no NaN), got {(a, b, c, d)}")
        if (
            (math.isinf(a) and a != b)
            or (math.isinf(d) and d != c)
            or b == math.inf
            or c == -math.inf
        ):
            raise ValueError(
                "Trapezoid allows -inf only as a == b (left shoulder) and +inf only as "
                f"c == d (right shoulder), got {(a, b, c, d)}"
            )

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        """Membership degrees in [0, 1], elementwise."""
        x = np.asarray(x, dtype=np.float64)
        with np.errstate(over="ignore"):  # a steep edge: the ratio overflows to inf, clipped to 1
            rise = (
                (x >= self.b).astype(np.float64)
                if self.a == self.b
                else (x - self.a) / (self.b - self.a)
            )
            fall = (
                (x <= self.c).astype(np.float64)
                if self.c == self.d
                else (self.d - x) / (self.d - self.c)
            )
        return np.clip(np.minimum(rise, fall), 0.0, 1.0)

    def one(self, x: float) -> float:
        """Membership of one number, in plain Python (the single-call hot path)."""
        if x < self.b:
            if self.a == self.b or x <= self.a:
                return 0.0
            return (x - self.a) / (self.b - self.a)
        if x > self.c:
            if self.c == self.d or x >= self.d:
                return 0.0
            return (self.d - x) / (self.d - self.c)
        return 1.0


@dataclass(frozen=True)
class FuzzyVariable:
    """A linguistic variable: named terms, each a :class:`Trapezoid` over the variable's unit."""

    name: str
    terms: Mapping[str, Trapezoid]

    def __post_init__(self) -> None:
        if not self.terms:
            raise ValueError(f"FuzzyVariable {self.name!r} needs at least one term")
        for term, mf in self.terms.items():
            if not isinstance(mf, Trapezoid):
                raise ValueError(f"term {term!r} of {self.name!r} must be a Trapezoid, got {mf!r}")


@dataclass(frozen=True)
class FuzzyRule:
    """IF input_0 IS when[0] AND input_1 IS when[1] ... THEN output IS then.

    An antecedent of None means "any value" (the input does not take part in the rule)."""

    when: tuple[str | None, ...]
    then: str


class FlatMamdani(NamedTuple):
    """The single path of a :class:`MamdaniSystem` (:meth:`MamdaniSystem.evaluate_one`) as
    plain arrays, for a compiled twin of it (the whole-body cell's, in
    :mod:`ttc_gym.sim.compiled_sets`) that must give the same output to the bit: the very
    constants the single path computes with, nothing recomputed. :meth:`MamdaniSystem.flat`
    builds it."""

    terms: NDArray[np.float64]
    """(n_inputs, most terms, 6): each input term's a, b, c, d, 1 / (b - a) and 1 / (d - c)
    (0 where that edge is vertical or absent: ``a == b``, ``c == d``); an input with fewer
    terms is padded with zeros, which no rule names."""
    rules: NDArray[np.int64]
    """(n_rules, n_inputs + 1): each rule's antecedent term per input (-1: any value), and
    its consequent's output term last."""
    levels: NDArray[np.float64]
    """(2 ** n_out, 5, samples + 1): for each set of output terms (a bit mask), the level
    table's five rows (:class:`_LevelTables`); the sorted levels (row 0) padded with +inf, so
    that a bisection of the whole row finds what one of the table's own levels finds, the
    other rows with zeros; mask 0 is unused."""
    no_fire_value: float
    min_strength: float


@dataclass(frozen=True)
class MamdaniSystem:
    """A Mamdani inference system with one output on a bounded universe.

    Attributes:
        inputs: the input variables, in the order :meth:`evaluate` takes them.
        output: the output variable; its terms should lie inside ``universe``.
        rules: the rule base.
        universe: (low, high) of the output, sampled at ``resolution`` points for defuzzifying.
        resolution: number of samples of the output universe, >= 3.
        no_fire_value: the output where no rule fires (alpha = 1: no relaxation, the safe side).
    """

    inputs: tuple[FuzzyVariable, ...]
    output: FuzzyVariable
    rules: tuple[FuzzyRule, ...]
    universe: tuple[float, float] = (0.0, 1.0)
    resolution: int = 201
    no_fire_value: float = 1.0
    _tables: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lo, hi = self.universe
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(
                f"universe must be finite (low, high) with low < high, got {self.universe}"
            )
        if int(self.resolution) != self.resolution or self.resolution < 3:
            raise ValueError(f"resolution must be an integer >= 3, got {self.resolution!r}")
        if not self.rules:
            raise ValueError("rules must not be empty")
        out_terms = list(self.output.terms)
        for k, rule in enumerate(self.rules):
            if len(rule.when) != len(self.inputs):
                raise ValueError(
                    f"rules[{k}] has {len(rule.when)} antecedents, the system has "
                    f"{len(self.inputs)} inputs ({', '.join(v.name for v in self.inputs)})"
                )
            for var, term in zip(self.inputs, rule.when, strict=True):
                if term is not None and term not in var.terms:
                    raise ValueError(
                        f"rules[{k}] uses term {term!r} of input {var.name!r}; "
                        f"allowed: {', '.join(map(repr, var.terms))} or None"
                    )
            if rule.then not in self.output.terms:
                raise ValueError(
                    f"rules[{k}] concludes {rule.then!r}; output {self.output.name!r} has "
                    f"{', '.join(map(repr, out_terms))}"
                )
        self._build_tables()

    def _build_tables(self) -> None:
        lo, hi = self.universe
        out_terms = list(self.output.terms)
        y = np.linspace(lo, hi, int(self.resolution))
        mu_out = np.stack([self.output.terms[t](y) for t in out_terms])  # (n_out, M)
        # The centroid of the linear interpolant of mu on the grid is num / den, with both linear
        # in the samples of mu: precompute their weights once (exact, like scikit-fuzzy).
        h = np.diff(y)
        w_den = np.zeros_like(y)
        w_den[:-1] += h / 2
        w_den[1:] += h / 2
        w_num = np.zeros_like(y)
        w_num[:-1] += h * (2 * y[:-1] + y[1:]) / 6
        w_num[1:] += h * (y[:-1] + 2 * y[1:]) / 6
        # rules grouped by consequent: index lists into the rule base
        groups = tuple(tuple(k for k, r in enumerate(self.rules) if r.then == t) for t in out_terms)
        compiled = tuple(
            tuple(
                (i, var.terms[term])
                for i, (var, term) in enumerate(zip(self.inputs, r.when, strict=True))
                if term is not None
            )
            for r in self.rules
        )
        firing = _compile_strengths(self.inputs, self.rules, out_terms)
        fast = (firing, _LevelTables(mu_out, w_den, w_num))
        # every centroid lies where the sampled output sets' interpolants can be non-zero: from
        # the sample before the first non-zero one to the sample after the last
        nonzero = np.flatnonzero(mu_out.max(axis=0) > 0.0)
        if nonzero.size:
            low = float(y[max(nonzero[0] - 1, 0)])
            high = float(y[min(nonzero[-1] + 1, len(y) - 1)])
        else:
            low = high = self.no_fire_value
        slack = 1e-9 * (1.0 + abs(lo) + abs(hi))  # room for the rounding of num / den
        span = (
            min(low, self.no_fire_value) - slack,
            max(high, self.no_fire_value) + slack,
        )
        object.__setattr__(self, "_tables", (mu_out, w_num, w_den, groups, compiled, fast, span))

    @property
    def output_range(self) -> tuple[float, float]:
        """(low, high) that bound every output of this system, the no-fire value included (with
        a margin of 1e-9 for rounding): the span of the sampled output sets' support. The Fuzzy
        ISO shield uses it to skip the pairs that cannot decide a whole-body tick."""
        return self._tables[6]

    # Pickling (a process pool, Ray, a saved env): the tables hold a function compiled with exec,
    # which pickle cannot name; they are derived data, so they are dropped and rebuilt.
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_tables"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._build_tables()

    def flat(self) -> FlatMamdani | None:
        """This system's single path as arrays (:class:`FlatMamdani`), or None when its output
        has more than :attr:`_LevelTables.EAGER_TERMS` terms (its level tables are built on
        first use, not all up front: a twin has no tables to copy)."""
        _, levels = self._tables[5]
        n_out = len(self.output.terms)
        if n_out > _LevelTables.EAGER_TERMS:
            return None
        most = max(len(v.terms) for v in self.inputs)
        terms = np.zeros((len(self.inputs), most, 6))
        for i, var in enumerate(self.inputs):
            for j, mf in enumerate(var.terms.values()):
                rise = _slope(mf.a, mf.b)  # as _membership_source
                fall = _slope(mf.c, mf.d)
                terms[i, j] = mf.a, mf.b, mf.c, mf.d, rise, fall
        index = [{t: j for j, t in enumerate(var.terms)} for var in self.inputs]
        out_index = {t: j for j, t in enumerate(self.output.terms)}
        rules = np.array(
            [
                [-1 if t is None else index[i][t] for i, t in enumerate(r.when)]
                + [out_index[r.then]]
                for r in self.rules
            ],
            dtype=np.int64,
        )
        table = np.zeros((1 << n_out, 5, int(self.resolution) + 1))
        table[:, 0] = math.inf
        for mask in range(1, 1 << n_out):
            for r, row in enumerate(levels.tables.get(mask) or levels.build(mask)):
                table[mask, r, : len(row)] = row
        return FlatMamdani(terms, rules, table, float(self.no_fire_value), MIN_STRENGTH)

    def evaluate(self, *x: ArrayLike) -> NDArray[np.float64] | float:
        """The crisp output for inputs broadcasting together; a float for scalar inputs."""
        if len(x) != len(self.inputs):
            raise ValueError(f"evaluate takes {len(self.inputs)} inputs, got {len(x)}")
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in x))
        shape = arrays[0].shape
        flat = [a.reshape(-1) for a in arrays]
        mu_out, w_num, w_den, groups, compiled = self._tables[:5]
        ones = np.ones_like(flat[0])
        strength = []
        for antecedents in compiled:
            s = ones
            for i, mf in antecedents:
                s = np.minimum(s, mf(flat[i]))
            strength.append(s)
        # (n_out, N): the strength of each consequent; its clipped set, aggregated by max: (N, M)
        per_out = np.stack(
            [np.max([strength[k] for k in g], axis=0) if g else 0.0 * ones for g in groups]
        )
        per_out[per_out < MIN_STRENGTH] = 0.0  # (NaN stays NaN: it is caught below)
        agg = np.minimum(per_out[:, :, None], mu_out[:, None, :]).max(axis=0)
        den = agg @ w_den
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(den > 0.0, (agg @ w_num) / den, self.no_fire_value)
        bad = ~np.all(np.isfinite(np.stack(flat)), axis=0)
        out[bad] = np.nan
        out = out.reshape(shape)
        return out if shape else float(out)

    def evaluate_one(self, *x: float) -> float:
        """:meth:`evaluate` for one input tuple: plain Python up to the aggregation."""
        if not all(math.isfinite(v) for v in x):
            return math.nan
        return self._evaluate_finite(x)

    def _evaluate_finite(self, x: tuple[float, ...]) -> float:
        """:meth:`evaluate_one` for inputs known to be finite (the shields check them first)."""
        firing, levels = self._tables[5]
        fired = firing(*x)  # [(strength, term)] of the terms that fire
        if not fired:
            return self.no_fire_value
        n = len(fired)
        if n == 2:  # the common case: the order sort(reverse=True) gives, without the sort
            if fired[0] < fired[1]:
                fired.reverse()
        elif n > 2:
            fired.sort(reverse=True)  # strongest first (the order of ties does not matter)
        tables = levels.tables
        t, j = fired[0]
        mask = 1 << j
        values, m_den, m_num, w_den, w_num = tables.get(mask) or levels.build(mask)
        i = bisect_right(values, t)
        den = m_den[i] + t * w_den[i]
        num = m_num[i] + t * w_num[i]
        for t, j in fired[1:]:
            i = bisect_right(values, t)  # the band of the terms so far ends at this level
            den -= m_den[i] + t * w_den[i]
            num -= m_num[i] + t * w_num[i]
            mask |= 1 << j
            values, m_den, m_num, w_den, w_num = tables.get(mask) or levels.build(mask)
            i = bisect_right(values, t)
            den += m_den[i] + t * w_den[i]
            num += m_num[i] + t * w_num[i]
        return num / den if den > 0.0 else self.no_fire_value


def _slope(lo: float, hi: float) -> float:
    """``1 / (hi - lo)``, the slope of a trapezoid's edge from ``lo`` to ``hi``; 0.0 for an
    edge taken as vertical: ``lo == hi``, an infinite side, or an edge so short (a subnormal
    width) that the slope overflows, which would make a membership above 1."""
    if lo == hi:
        return 0.0
    k = 1 / (hi - lo)
    return k if math.isfinite(k) else 0.0


def _membership_source(mf: Trapezoid, x: str, const) -> str:
    """A Python expression for mf(x), constants bound by ``const`` (the hot path, inlined)."""
    rise = fall = "0.0"  # vertical edges (and the shoulders' infinite sides)
    if _slope(mf.a, mf.b):
        a, k = const(mf.a), const(_slope(mf.a, mf.b))
        rise = f"(0.0 if {x} <= {a} else ({x} - {a}) * {k})"
    if _slope(mf.c, mf.d):
        d, k = const(mf.d), const(_slope(mf.c, mf.d))
        fall = f"(0.0 if {x} >= {d} else ({d} - {x}) * {k})"
    return f"({rise} if {x} < {const(mf.b)} else ({fall} if {x} > {const(mf.c)} else 1.0))"


def _compile_strengths(inputs, rules, out_terms):
    """Compile the rule base into one straight-line function: inputs -> [(strength, term
    index)] of the output terms that fire (strength: max over the term's rules of the min over
    their antecedents, >= :data:`MIN_STRENGTH`). Same strengths as the vectorised path of
    :meth:`MamdaniSystem.evaluate`, several times faster than loops over the rule objects,
    which a 100 Hz control loop notices."""
    consts: dict[str, float] = {}

    def const(value: float) -> str:
        name = f"k{len(consts)}"
        consts[name] = float(value)
        return name

    min_strength = const(MIN_STRENGTH)
    args = [f"x{i}" for i in range(len(inputs))]
    lines = [f"def strengths({', '.join(args)}):"]
    for i, var in enumerate(inputs):
        for j, mf in enumerate(var.terms.values()):
            lines.append(f"    m{i}_{j} = {_membership_source(mf, args[i], const)}")
    index = [{t: j for j, t in enumerate(var.terms)} for var in inputs]
    for k, rule in enumerate(rules):
        names = [f"m{i}_{index[i][t]}" for i, t in enumerate(rule.when) if t is not None]
        lines.append(f"    r{k} = {names[0] if names else '1.0'}")
        for n in names[1:]:
            lines.append(f"    r{k} = {n} if {n} < r{k} else r{k}")
    lines.append("    fired = []")
    for j, term in enumerate(out_terms):
        lines.append(f"    o{j} = 0.0")
        for k, rule in enumerate(rules):
            if rule.then == term:
                lines.append(f"    o{j} = r{k} if r{k} > o{j} else o{j}")
        lines.append(f"    if o{j} >= {min_strength}:")
        lines.append(f"        fired.append((o{j}, {j}))")
    lines.append("    return fired")
    namespace = dict(consts)
    exec("\n".join(lines), namespace)  # generated from validated numbers only
    return namespace["strengths"]


class _LevelTables:
    """For each set of output terms (a bit mask), G(t) = sum_m w_m min(M_m, t) as prefix sums
    over the sorted M_m = max over the set of the sampled memberships (see the module
    docstring): ``values`` (sorted M > 0), the prefix sums of M w and the suffix sums of w, for
    the centroid's denominator and numerator weights, as Python lists for :func:`bisect_right`.
    Built up front for up to 6 output terms (63 sets: no first-use delay in a control loop), on
    first use beyond."""

    EAGER_TERMS = 6

    def __init__(self, mu_out: NDArray[np.float64], w_den, w_num) -> None:
        self.mu_out, self.w_den, self.w_num = mu_out, w_den, w_num
        self.tables: dict[int, tuple[list[float], ...]] = {}
        if len(mu_out) <= self.EAGER_TERMS:
            for mask in range(1, 1 << len(mu_out)):
                self.build(mask)

    def build(self, mask: int) -> tuple[list[float], ...]:
        rows = [j for j in range(len(self.mu_out)) if mask >> j & 1]
        m = self.mu_out[rows].max(axis=0)
        order = np.argsort(m, kind="stable")
        order = order[m[order] > 0.0]
        m, w_den, w_num = m[order], self.w_den[order], self.w_num[order]
        table = (
            m.tolist(),
            np.concatenate(([0.0], np.cumsum(m * w_den))).tolist(),
            np.concatenate(([0.0], np.cumsum(m * w_num))).tolist(),
            np.concatenate((np.cumsum(w_den[::-1])[::-1], [0.0])).tolist(),
            np.concatenate((np.cumsum(w_num[::-1])[::-1], [0.0])).tolist(),
        )
        self.tables[mask] = table
        return table
