"""The chapter's Evaluation I simulator: two spheres, vectorised over runs (section 1.5.1).

A robot sphere (the end effector) moves at its nominal speed along its main direction, a human
sphere (the hand) at a speed drawn per run; at every 100 Hz tick white Gaussian noise is added
to each axis of the velocities, the shield sees those velocities, and both spheres move with
them. Algorithm 1 runs through :class:`~ttc_gym.safety.BatchSafetyMonitor`; a run ends at its
safety stop (the chapter "finished the simulation" there) or at the time limit.

All runs of a case advance together: one NumPy evaluation of the shield per tick over the runs
still moving. :func:`simulate_loop` is the same simulation one run at a time, in plain Python
with :class:`~ttc_gym.safety.SafetyMonitor`: the reference for tests and for the speed-up.

The chapter leaves three readings open; each is a field of :class:`TwoSphereConfig`:
``speed_mode`` (the speeds of Eq. 1.7), ``noise_on`` (which velocities carry the noise) and
``distance`` (ISO's distance and the reported final distance between surfaces or centres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.taxonomy import Scenario
from ttc_gym.safety import (
    SPEED_MODES,
    BatchSafetyMonitor,
    ISOParams,
    MamdaniSystem,
    SafetyMonitor,
    Shield,
    _checks,
    make_shield,
)

__all__ = [
    "NOISE_TARGETS",
    "PRESETS",
    "RunBatch",
    "TwoSphereConfig",
    "draw_noise",
    "make_method_shields",
    "simulate",
    "simulate_loop",
]

NOISE_TARGETS: tuple[str, ...] = ("both", "human", "robot", "none")
DISTANCES: tuple[str, ...] = ("surface", "centre")
METHODS: tuple[str, ...] = ("ttc", "iso", "fuzzy_iso")
SCALED_METHODS: tuple[str, ...] = ("ttc_scaled", "iso_scaled", "fuzzy_iso_scaled")


@dataclass(frozen=True)
class TwoSphereConfig:
    """Settings of Evaluation I. Defaults are the ``paper`` preset: the chapter's numbers
    (section 1.5.1), and for the three readings it leaves open the combination that reproduces
    its published results best (README, "Reproducing Evaluation I"): speed magnitudes in Eq. 1.7,
    noise on the human's velocity, distances between surfaces, initial distances between
    surfaces."""

    dt_s: float = 0.01
    """Control period, s (100 Hz)."""
    horizon_s: float = 10.0
    """Time limit of a run, s."""
    robot_speed_mps: float = 0.2
    """The robot's nominal speed V_rn, m/s."""
    radius_m: float = 0.05
    """Radius of both spheres, m."""
    ttstop_s: float = 0.5
    """TTC threshold tt_stop, s."""
    brake_time_s: float = 0.5
    """T_b of Eq. 1.7 and 1.8, s (the chapter sets it equal to tt_stop)."""
    noise_dbw: float = -20.0
    """Power of the white Gaussian velocity noise on each axis, dBW (variance 10^(dBW/10))."""
    noise_on: str = "human"
    """Which velocities carry the noise: one of :data:`NOISE_TARGETS`."""
    speed_mode: str = "magnitude"
    """The ISO speed reading: one of :data:`~ttc_gym.safety.SPEED_MODES`."""
    distance: str = "surface"
    """The distance ISO and Fuzzy ISO compare with S: "surface" or "centre"."""
    final_distance: str = "surface"
    """The reported final human-robot distance: "surface" or "centre"."""
    initial_distance: str = "surface"
    """What the case's initial distance (0.9 m, 0.4 m) separates: "centre"s or "surface"s."""

    def __post_init__(self) -> None:
        for name in ("dt_s", "horizon_s", "robot_speed_mps", "radius_m", "ttstop_s"):
            _checks.positive(name, getattr(self, name))
        _checks.non_negative("brake_time_s", self.brake_time_s)
        if not math.isfinite(self.noise_dbw):
            raise ValueError(
                f"noise_dbw must be finite (use noise_on='none' for none), got {self.noise_dbw}"
            )
        _checks.choice("noise_on", self.noise_on, NOISE_TARGETS)
        _checks.choice("speed_mode", self.speed_mode, SPEED_MODES)
        _checks.choice("distance", self.distance, DISTANCES)
        _checks.choice("final_distance", self.final_distance, DISTANCES)
        _checks.choice("initial_distance", self.initial_distance, DISTANCES)

    @property
    def noise_std_mps(self) -> float:
        """Standard deviation of the noise on each axis, m/s (0.1 at -20 dBW)."""
        return math.sqrt(10.0 ** (self.noise_dbw / 10.0))

    @property
    def n_ticks(self) -> int:
        return round(self.horizon_s / self.dt_s)


PRESETS: dict[str, TwoSphereConfig] = {
    "paper": TwoSphereConfig(),
    # the most literal reading of the text: signed directed speeds, noise on both velocities
    "literal": TwoSphereConfig(noise_on="both", speed_mode="directed", initial_distance="centre"),
}
"""Named configurations; "paper" is the calibrated reproduction of the chapter."""


def make_method_shields(
    cfg: TwoSphereConfig, fuzzy: MamdaniSystem | None = None, scaled: bool = False
) -> dict[str, Shield]:
    """The three compared shields with the configuration's thresholds and readings; with
    ``scaled``, their speed-scaling twins (:mod:`~ttc_gym.safety.scaled`), named ``*_scaled``."""
    iso = ISOParams(reaction_time_s=cfg.brake_time_s, speed_mode=cfg.speed_mode)
    common = {"robot_radius_m": cfg.radius_m, "human_radius_m": cfg.radius_m}
    surface = cfg.distance == "surface"
    params = {
        "ttc": {"ttstop_s": cfg.ttstop_s},
        "iso": {"params": iso, "surface_distance": surface},
        "fuzzy_iso": {"params": iso, "fuzzy": fuzzy, "surface_distance": surface},
    }
    suffix = "_scaled" if scaled else ""
    return {m + suffix: make_shield(m + suffix, **kw, **common) for m, kw in params.items()}


def draw_noise(rng: np.random.Generator, n: int, cfg: TwoSphereConfig) -> tuple[NDArray, NDArray]:
    """Noise for every tick, run and axis, (n_ticks, n, 3) for the robot and for the human.

    Drawn once per case and shared by the methods (common random numbers: the methods differ
    only in their decisions)."""
    shape = (cfg.n_ticks, n, 3)
    sigma = cfg.noise_std_mps
    noise_r = (
        rng.normal(0.0, sigma, shape) if cfg.noise_on in ("both", "robot") else np.zeros(shape)
    )
    noise_h = (
        rng.normal(0.0, sigma, shape) if cfg.noise_on in ("both", "human") else np.zeros(shape)
    )
    return noise_r, noise_h


class RunBatch(NamedTuple):
    """Per-run results, arrays of shape (n,).

    Attributes:
        time_moving_s: time the robot moved before its safety stop (the horizon if none).
        final_distance_m: the human-robot distance at the stop (or the end), per ``distance``.
        min_surface_distance_m: the smallest surface distance seen at any tick of the run.
        collided: the spheres touched (surface distance <= 0) at some tick.
        stopped: a safety stop was issued before the time limit.
        path: the human's centres of one recorded run up to its end, (k, 3), or None.
        travelled_m: the robot's path length before the stop, (n,).
    """

    time_moving_s: NDArray[np.float64]
    final_distance_m: NDArray[np.float64]
    min_surface_distance_m: NDArray[np.float64]
    collided: NDArray[np.bool_]
    stopped: NDArray[np.bool_]
    path: NDArray[np.float64] | None = None
    travelled_m: NDArray[np.float64] | None = None
    """The length of the robot's path before its stop (the horizon if none), m: time moving
    times the speed for a stop-only shield, less for a speed-scaling one."""


def _distances(p_r, p_h, cfg):
    centre = np.sqrt(np.einsum("ij,ij->i", p_r - p_h, p_r - p_h))
    surface = centre - 2.0 * cfg.radius_m
    return surface, (surface if cfg.final_distance == "surface" else centre)


def initial_state(scenario: Scenario, human_speeds: NDArray[np.float64], cfg: TwoSphereConfig):
    """The case's start for n runs; with ``initial_distance="surface"`` the hand starts a
    further 2 radii away along the line between the centres."""
    p_r, v_r, p_h, v_h = scenario.initial_state(human_speeds, cfg.robot_speed_mps)
    if cfg.initial_distance == "surface":
        start = np.asarray(scenario.human_start_m, dtype=np.float64)
        p_h += 2.0 * cfg.radius_m * start / np.linalg.norm(start)
    return p_r, v_r, p_h, v_h


def simulate(
    scenario: Scenario,
    shield: Shield,
    human_speeds: NDArray[np.float64],
    noise: tuple[NDArray, NDArray],
    cfg: TwoSphereConfig,
    record: int | None = None,
) -> RunBatch:
    """Run all ``len(human_speeds)`` runs of one case under one shield, together.

    Args:
        scenario: the case (initial positions and main directions).
        shield: the stop criterion; Algorithm 1 wraps it.
        human_speeds: the hand's speed of each run, m/s, shape (n,).
        noise: ``draw_noise(...)`` for these n runs.
        cfg: the settings.
        record: index of a run whose human path to return (for Fig. 1.3), or None.
    """
    human_speeds = np.asarray(human_speeds, dtype=np.float64)
    n = len(human_speeds)
    noise_r, noise_h = noise
    if noise_r.shape != (cfg.n_ticks, n, 3) or noise_h.shape != noise_r.shape:
        raise ValueError(
            f"noise must have shape {(cfg.n_ticks, n, 3)}, got {noise_r.shape}, {noise_h.shape}"
        )
    p_r, v_r0, p_h, v_h0 = initial_state(scenario, human_speeds, cfg)
    monitor = BatchSafetyMonitor(shield, n=n, nominal_speed_mps=cfg.robot_speed_mps)
    time_moving = np.full(n, cfg.horizon_s)
    travelled = np.zeros(n)
    final = np.empty(n)
    min_surface = np.full(n, np.inf)
    path = [p_h[record].copy()] if record is not None else None
    active = np.arange(n)
    for k in range(cfg.n_ticks):
        v_r = v_r0[active] + noise_r[k, active]
        v_h = v_h0[active] + noise_h[k, active]
        pr, ph = p_r[active], p_h[active]
        surface, reported = _distances(pr, ph, cfg)
        np.minimum.at(min_surface, active, surface)
        out = monitor.step(pr, v_r, ph, v_h, active=active)
        stop = out.stop_issued
        if stop.any():
            time_moving[active[stop]] = k * cfg.dt_s
            final[active[stop]] = reported[stop]
        go = ~stop
        active = active[go]
        if active.size == 0:
            break
        # a speed-scaling shield saw the nominal velocity (scale 1) and chose the scale the
        # robot moves at; the noise stays the sensor's (a stop-only shield's scale is 1)
        step_r = v_r[go] + (out.speed_mps[go, None] / cfg.robot_speed_mps - 1.0) * v_r0[active]
        travelled[active] += np.sqrt(np.einsum("ij,ij->i", step_r, step_r)) * cfg.dt_s
        p_r[active] = pr[go] + step_r * cfg.dt_s
        p_h[active] = ph[go] + v_h[go] * cfg.dt_s
        if path is not None and record in active:
            path.append(p_h[record].copy())
    if active.size:
        surface, reported = _distances(p_r[active], p_h[active], cfg)
        np.minimum.at(min_surface, active, surface)
        final[active] = reported
    return RunBatch(
        time_moving,
        final,
        min_surface,
        min_surface <= 0.0,
        monitor.stopped.copy(),
        None if path is None else np.array(path),
        travelled,
    )


def simulate_loop(
    scenario: Scenario,
    shield: Shield,
    human_speeds: NDArray[np.float64],
    noise: tuple[NDArray, NDArray],
    cfg: TwoSphereConfig,
) -> RunBatch:
    """:func:`simulate` one run at a time in plain Python (the reference; slow)."""
    n = len(human_speeds)
    noise_r, noise_h = noise
    p_r0, v_r0, p_h0, v_h0 = initial_state(
        scenario, np.asarray(human_speeds, dtype=np.float64), cfg
    )
    out = {k: np.empty(n) for k in ("time", "final", "min", "travelled")}
    stopped = np.zeros(n, dtype=bool)
    r2 = 2.0 * cfg.radius_m
    for i in range(n):
        monitor = SafetyMonitor(shield, nominal_speed_mps=cfg.robot_speed_mps)
        p_r, p_h = p_r0[i].tolist(), p_h0[i].tolist()
        min_s, time_moving, travelled = math.inf, cfg.horizon_s, 0.0
        nr, nh = noise_r[:, i].tolist(), noise_h[:, i].tolist()
        vr0, vh0 = v_r0[i].tolist(), v_h0[i].tolist()
        for k in range(cfg.n_ticks):
            v_r = [a + b for a, b in zip(vr0, nr[k], strict=True)]
            v_h = [a + b for a, b in zip(vh0, nh[k], strict=True)]
            centre = math.dist(p_r, p_h)
            min_s = min(min_s, centre - r2)
            tick = monitor.step(p_r, v_r, p_h, v_h)
            if tick.stopped:
                time_moving = k * cfg.dt_s
                stopped[i] = True
                break
            scale = tick.speed_mps / cfg.robot_speed_mps
            v_r = [a * scale + b for a, b in zip(vr0, nr[k], strict=True)]
            travelled += math.hypot(*v_r) * cfg.dt_s
            p_r = [p + v * cfg.dt_s for p, v in zip(p_r, v_r, strict=True)]
            p_h = [p + v * cfg.dt_s for p, v in zip(p_h, v_h, strict=True)]
        else:
            centre = math.dist(p_r, p_h)
            min_s = min(min_s, centre - r2)
        out["time"][i], out["min"][i], out["travelled"][i] = time_moving, min_s, travelled
        out["final"][i] = centre - r2 if cfg.final_distance == "surface" else centre
    return RunBatch(
        out["time"], out["final"], out["min"], out["min"] <= 0.0, stopped, None, out["travelled"]
    )
