"""The falsification's work, cut into units that run anywhere and give the same numbers.

A run (:class:`FalsifyRun`: the shield, the space, the budget and the seed) is cut into work
units (:class:`FalsifyUnit`) of two phases:

1. the **random baseline**, in chunks of :data:`CHUNK` motions drawn uniformly from the cube,
   and the search's **screening**, a fifth of its budget drawn the same way (other seeds);
2. :data:`CMA_RUNS` independent **CMA-ES** runs (Hansen's ``cma``, bounds [0, 1]) sharing the
   rest of the budget: run ``r`` starts from the screening's ``r``-th best motion and restarts
   from its ``r + CMA_RUNS``-th, ``r + 2 CMA_RUNS``-th ... each time it converges (a plateau of
   harmless motions with rare dangerous ones defeats a search from the cube's centre). CMA-ES
   minimises ``min separation while moving - 10 x robot speed at contact``: once in contact,
   faster first, then deeper.

Every unit draws from generators seeded by the run's seed and its own index, so the units may
run in this process, in a local pool or on a Ray cluster
(:func:`~ttc_gym.benchmarks.suite.runner.run_units`) in any order and the merged result
(:func:`merge`) is the same. A unit's result is a small JSON-able dict, which
:class:`UnitLog` appends to disk as it comes: an interrupted run goes on from there.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ttc_gym.humans.adversary import HandMotionSpace
from ttc_gym.safety import make_shield
from ttc_gym.sim.adversarial import AdversaryConfig, simulate_motions
from ttc_gym.utils.cli import atomic_write_text

__all__ = [
    "CHUNK",
    "CMA_RUNS",
    "Best",
    "FalsifyRun",
    "FalsifyUnit",
    "UnitLog",
    "UnitLogError",
    "cma_units",
    "evaluate",
    "first_units",
    "merge",
    "run_falsify_unit",
    "run_here",
    "screen_starts",
]

CHUNK = 500
"""Motions per unit of random sampling or screening."""
CMA_RUNS = 4
"""Independent CMA-ES runs sharing the search's budget after the screening."""
STARTS_PER_RUN = 16
"""Screened starts handed to each CMA-ES run (then uniform random ones)."""


@dataclass(frozen=True)
class FalsifyRun:
    """What defines a falsification: the same run gives the same numbers."""

    shield: str
    shield_params: tuple[tuple[str, object], ...] = ()
    budget: int = 4000
    popsize: int = 40
    seed: int = 0
    min_start_gap_m: float = 0.02
    sensor_latency_s: float = 0.0
    table_below_m: float | None = 0.10
    """A table this far under the robot's centre (the cell's); None: no table."""

    @property
    def screen_size(self) -> int:
        return max(2 * self.popsize, self.budget // 5)

    def make(self):
        """(shield, space, simulator config); raises ``ValueError`` for bad settings."""
        shield = make_shield(self.shield, **dict(self.shield_params))
        cfg = self.adversary_config()
        space = HandMotionSpace(self.min_start_gap_m, cfg.floor_z_m, 2.0 * cfg.radius_m)
        return shield, space, cfg

    def adversary_config(self) -> AdversaryConfig:
        table = np.inf if self.table_below_m is None else self.table_below_m
        return AdversaryConfig(sensor_latency_s=self.sensor_latency_s, table_below_m=table)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["shield_params"] = dict(self.shield_params)
        return d


@dataclass(frozen=True)
class FalsifyUnit:
    """One piece of a run: ``kind`` is ``"random"``, ``"screen"`` or ``"cma"``; ``size``
    motions; a CMA-ES run's ``starts`` (points of the cube, best first)."""

    run: FalsifyRun
    kind: str
    index: int
    size: int
    starts: tuple[tuple[float, ...], ...] = ()

    @property
    def key(self) -> str:
        return f"{self.kind}-{self.index}"


def evaluate(shield, space: HandMotionSpace, x: np.ndarray, cfg: AdversaryConfig) -> dict:
    """Run the motions ``x`` (points of the unit cube, (n, d)); per motion its min separation
    while the robot moved, the robot's speed at contact and the search's objective."""
    r = simulate_motions(shield, space.decode(x), cfg)
    sep, speed = r.min_separation_moving_m, r.contact_speed_mps
    sep_clean = np.where(np.isfinite(sep), sep, 10.0)  # never moved near the hand: far
    # first faster at contact (the harm a contact does), then closer
    return {"min_sep": sep_clean, "contact_speed": speed, "objective": sep_clean - 10.0 * speed}


class Best:
    """The closest and the fastest motions seen so far, and how many had a contact."""

    def __init__(self):
        self.x_sep = self.x_speed = None
        self.sep, self.speed = np.inf, 0.0
        self.contacts, self.n, self.restarts = 0, 0, 0

    def update(self, x: np.ndarray, out: dict) -> None:
        i = int(np.argmin(out["min_sep"]))
        if out["min_sep"][i] < self.sep:
            self.sep, self.x_sep = float(out["min_sep"][i]), x[i].copy()
        j = int(np.argmax(out["contact_speed"]))
        if out["contact_speed"][j] > self.speed:
            self.speed, self.x_speed = float(out["contact_speed"][j]), x[j].copy()
        self.contacts += int((out["contact_speed"] > 0).sum())
        self.n += len(x)

    def absorb(self, result: dict) -> None:
        """Merge a unit's result (:func:`run_falsify_unit`), strictly better only: merged in a
        fixed order, ties resolve the same way every time."""
        if result["x_sep"] is not None and result["sep"] < self.sep:
            self.sep, self.x_sep = result["sep"], np.array(result["x_sep"])
        if result["x_speed"] is not None and result["speed"] > self.speed:
            self.speed, self.x_speed = result["speed"], np.array(result["x_speed"])
        self.contacts += result["contacts"]
        self.n += result["n"]
        self.restarts += result.get("restarts", 0)

    def as_result(self) -> dict:
        return {
            "n": self.n,
            "contacts": self.contacts,
            "sep": float(self.sep),
            "x_sep": None if self.x_sep is None else self.x_sep.tolist(),
            "speed": float(self.speed),
            "x_speed": None if self.x_speed is None else self.x_speed.tolist(),
            "restarts": self.restarts,
        }


def first_units(run: FalsifyRun) -> list[FalsifyUnit]:
    """Phase 1: the random baseline's chunks, then the screening's."""
    out = []
    for kind, total in (("random", run.budget), ("screen", run.screen_size)):
        for i, start in enumerate(range(0, total, CHUNK)):
            out.append(FalsifyUnit(run, kind, i, min(CHUNK, total - start)))
    return out


def screen_starts(run: FalsifyRun, results: dict[str, dict]) -> list[list[float]]:
    """The screened motions best first (by the objective; ties by unit, then position)."""
    pool = []
    for unit in first_units(run):
        if unit.kind == "screen":
            pool += [(obj, unit.index, k, x) for k, (obj, x) in enumerate(results[unit.key]["top"])]
    pool.sort(key=lambda item: item[:3])
    return [x for *_, x in pool]


def cma_units(run: FalsifyRun, starts: list[list[float]]) -> list[FalsifyUnit]:
    """Phase 2: the CMA-ES runs, each with its share of the budget and its starts."""
    rest = run.budget - run.screen_size
    out = []
    for r in range(CMA_RUNS):
        size = rest // CMA_RUNS + (r < rest % CMA_RUNS)
        if size > 0:
            mine = tuple(tuple(x) for x in starts[r::CMA_RUNS])
            out.append(FalsifyUnit(run, "cma", r, size, mine))
    return out


def run_falsify_unit(unit: FalsifyUnit) -> dict:
    """Run one unit; its result (:meth:`Best.as_result`, and for a screening chunk its
    ``STARTS_PER_RUN x CMA_RUNS`` best motions as ``top``: [objective, x] pairs)."""
    shield, space, cfg = unit.run.make()
    best = Best()
    if unit.kind in ("random", "screen"):
        rng = np.random.default_rng([unit.run.seed, 1 if unit.kind == "random" else 2, unit.index])
        x = rng.uniform(size=(unit.size, space.dim))
        out = evaluate(shield, space, x, cfg)
        best.update(x, out)
        result = best.as_result()
        if unit.kind == "screen":
            order = np.argsort(out["objective"], kind="stable")[: STARTS_PER_RUN * CMA_RUNS]
            result["top"] = [[float(out["objective"][i]), x[i].tolist()] for i in order]
        return result
    if unit.kind != "cma":
        raise ValueError(f"unit kind must be random, screen or cma, got {unit.kind!r}")
    _cma(unit, shield, space, cfg, best)
    return best.as_result()


def _cma(unit: FalsifyUnit, shield, space, cfg, best: Best) -> None:
    import cma

    run = unit.run
    rng = np.random.default_rng([run.seed, 3, unit.index])
    while best.n < unit.size:
        k = best.restarts
        x0 = np.array(unit.starts[k]) if k < len(unit.starts) else rng.uniform(size=space.dim)
        opts = {"bounds": [0.0, 1.0], "popsize": run.popsize, "verbose": -9, "tolfun": 1e-6,
                "seed": int(run.seed * 1000 + unit.index * 100 + k + 1)}  # fmt: skip
        es = cma.CMAEvolutionStrategy(x0, 0.1, opts)
        while not es.stop() and best.n < unit.size:
            xs = es.ask()
            x = np.clip(np.array(xs), 0.0, 1.0)[: unit.size - best.n]
            out = evaluate(shield, space, x, cfg)
            best.update(x, out)
            if len(x) < len(xs):
                break
            es.tell(xs, out["objective"].tolist())
        best.restarts += 1


def merge(units: list[FalsifyUnit], results: dict[str, dict], kinds: tuple[str, ...]) -> Best:
    """The units of ``kinds`` merged in their order."""
    best = Best()
    for unit in units:
        if unit.kind in kinds:
            best.absorb(results[unit.key])
    return best


def run_here(run: FalsifyRun) -> tuple[Best, Best]:
    """The whole run in this process: (the search's best, random sampling's best)."""
    results = {u.key: run_falsify_unit(u) for u in first_units(run)}
    units = first_units(run) + cma_units(run, screen_starts(run, results))
    results |= {u.key: run_falsify_unit(u) for u in units if u.kind == "cma"}
    return merge(units, results, ("screen", "cma")), merge(units, results, ("random",))


class UnitLogError(ValueError):
    """The folder holds another run's units."""


class UnitLog:
    """``units.jsonl`` in the output folder: the run's settings on its first line, then one
    line per finished unit (``{"key": ..., "result": ...}``), appended and flushed as each
    comes. Read back, a torn last line (the process died writing it) is dropped."""

    def __init__(self, path: Path, run: FalsifyRun):
        self.path, self.run = Path(path), run
        self.results: dict[str, dict] = {}
        header = {"falsify_run": run.as_dict()}
        if self.path.exists():
            lines = self.path.read_text().splitlines()
            try:
                found = json.loads(lines[0]) if lines else None
            except json.JSONDecodeError:
                found = None
            if found != json.loads(json.dumps(header)):
                raise UnitLogError(
                    f"{self.path} holds another falsification ({self._describe(found)}); use "
                    "another --out or remove it"
                )
            for k, line in enumerate(lines[1:], start=1):
                try:
                    item = json.loads(line)
                except json.JSONDecodeError:
                    if k == len(lines) - 1:
                        break  # torn by an interruption: that unit runs again
                    raise UnitLogError(f"{self.path}: line {k + 1} is not JSON") from None
                self.results[item["key"]] = item["result"]
        self._header = json.dumps(header)
        self._file = None

    @staticmethod
    def _describe(found) -> str:
        if not isinstance(found, dict) or "falsify_run" not in found:
            return "not a falsification's log"
        return ", ".join(f"{k}={v}" for k, v in found["falsify_run"].items())

    def open(self) -> None:
        """Rewrite what was read whole (dropping a torn line), then append from there."""
        body = [self._header] + [
            json.dumps({"key": k, "result": v}) for k, v in self.results.items()
        ]
        atomic_write_text(self.path, "\n".join(body) + "\n")
        self._file = open(self.path, "a")  # noqa: SIM115 (closed in close())

    def append(self, key: str, result: dict) -> None:
        self.results[key] = result
        self._file.write(json.dumps({"key": key, "result": result}) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
