"""The suite's work unit: one seeded episode of ``TrayCollab-v0`` in one setting, and its row.

A :class:`WorkUnit` names everything that decides an episode (shield, human model, interaction
level, planner, seed, time limit); :func:`run_unit` builds a fresh env for it, runs the episode
and returns its row, a flat dict of :data:`COLUMNS`. The row depends on the unit alone, so the
same unit gives the same row in any process, on any backend (local pool or Ray).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import asdict, dataclass

from ttc_gym.agents.scripted import PLANNERS, make_planner

from ttc_gym.envs.task import INTERACTIONS, check_max_episode_s
from ttc_gym.humans.factory import HUMAN_NAMES, check_human
from ttc_gym.humans.population import check_population
from ttc_gym.safety import ALL_SHIELD_NAMES

__all__ = [
    "COLUMNS",
    "HUMAN_NAMES",
    "WorkUnit",
    "check_human",
    "check_planner",
    "matrix",
    "params_text",
    "run_unit",
]


SCRIPTED_PLANNERS = tuple(PLANNERS)

# (name, type) of each column of episodes.csv, in order; "float?" may be empty (None).
COLUMNS: tuple[tuple[str, str], ...] = (
    ("unit", "str"),
    ("shield", "str"),
    ("human", "str"),
    ("interaction", "str"),
    ("planner", "str"),
    ("seed", "int"),
    ("max_episode_s", "float"),
    ("targets_per_min", "float"),
    ("robot_targets_per_min", "float"),
    ("time_moving_frac", "float"),
    ("n_stops", "int"),
    ("episode_min_separation_m", "float"),
    ("min_separation_moving_m", "float"),
    ("contacts_moving", "int"),
    ("contacts_stopped", "int"),
    ("completion_time_s", "float?"),
    ("targets_filled_robot", "int"),
    ("targets_filled_human", "int"),
    ("time_moving_s", "float"),
    ("time_stopped_s", "float"),
    ("sim_time_s", "float"),
    ("steps", "int"),
    ("return", "float"),
    ("terminated", "bool"),
    ("population", "str"),
    ("arm_contacts_moving", "int"),
    ("arm_contacts_stopped", "int"),
    ("episode_min_separation_person_m", "float"),
    ("n_startles", "int"),
    ("n_lapses", "int"),
    ("robot_idle_frac", "float"),
    ("human_idle_frac", "float"),
    ("concurrent_activity_frac", "float"),
    ("functional_delay_s", "float"),
    ("human_wait_s", "float"),
    ("params", "str"),
)
"""The fluency metrics (Hoffman 2019) and the arm's contacts are the env's ``info`` of the
episode's last step (:mod:`ttc_gym.envs.metrics`)."""


def check_planner(planner: str) -> str:
    """``planner`` if it is a scripted planner's name, a shipped model's name
    (``ppo_ttc_high``) or an existing model ``.zip``."""
    from ttc_gym.agents.evaluate import resolve_planner

    return resolve_planner(planner)  # whether a file loads is tried by the bench's preflight


def params_text(params) -> str:
    """``(name, value)`` pairs as text, ``shield.ttstop_s=0.3;env.nominal_speed_mps=0.2`` ("" if
    none)."""
    return ";".join(f"{name}={value}" for name, value in params)


@dataclass(frozen=True)
class WorkUnit:
    """One episode of the suite's matrix."""

    shield: str
    human: str
    interaction: str
    planner: str
    seed: int
    max_episode_s: float = 180.0
    """The episode's simulated time limit, s."""
    population: str = "train"
    """The reactive co-worker's population (``"train"`` or ``"test"``; other humans ignore it)."""
    params: tuple[tuple[str, object], ...] = ()
    """What a sweep changed from the defaults: ``(name, value)`` pairs, each name a shield
    parameter as ``shield.NAME`` (``shield_params``) or an env argument as ``env.NAME``
    (:mod:`~ttc_gym.benchmarks.suite.sweep`); empty for a run at the defaults."""

    def __post_init__(self) -> None:
        if self.shield not in ALL_SHIELD_NAMES:
            raise ValueError(f"shield must be one of {list(ALL_SHIELD_NAMES)}, got {self.shield!r}")
        check_human(self.human)
        if self.interaction not in INTERACTIONS:
            raise ValueError(
                f"interaction must be one of {list(INTERACTIONS)}, got {self.interaction!r}"
            )
        check_planner(self.planner)
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        check_max_episode_s(self.max_episode_s)
        check_population(self.population)
        if not isinstance(self.params, tuple) or not all(
            isinstance(p, tuple) and len(p) == 2 and str(p[0]).split(".")[0] in ("shield", "env")
            for p in self.params
        ):
            raise ValueError(
                "params must be a tuple of (name, value) pairs named shield.NAME or env.NAME, "
                f"got {self.params!r}"
            )

    @property
    def params_text(self) -> str:
        """``params`` as text (:func:`params_text`), the ``params`` column of its row."""
        return params_text(self.params)

    @property
    def key(self) -> str:
        """A stable identifier: the unit's fields joined by ``/`` (``params`` only when some
        are given, so that a unit at the defaults keeps the key it had before sweeps)."""
        fields = [str(v) for k, v in asdict(self).items() if k != "params"]
        return "/".join(fields + ([self.params_text] if self.params else []))

    @property
    def setting(self) -> tuple[str, str, str]:
        """What the shields are compared within: (human, interaction, planner)."""
        return (self.human, self.interaction, self.planner)

    def make_env(self, **kwargs):
        """The unit's ``TrayCollab-v0`` (``kwargs``: more env arguments, e.g. rendering)."""
        import gymnasium as gym

        import ttc_gym  # noqa: F401  (registers TrayCollab-v0)

        shield_params = {n.split(".", 1)[1]: v for n, v in self.params if n.startswith("shield.")}
        env_params = {n.split(".", 1)[1]: v for n, v in self.params if n.startswith("env.")}
        return gym.make(
            "TrayCollab-v0",
            shield=self.shield,
            shield_params=shield_params or None,
            human=self.human,
            interaction=self.interaction,
            max_episode_s=self.max_episode_s,
            population=self.population,
            **env_params,
            **kwargs,
        )

    def make_planner(self, env):
        """The unit's planner: a scripted one seeded by the unit, or the saved model."""
        if self.planner in SCRIPTED_PLANNERS:
            return make_planner(self.planner, env, self.seed)
        from ttc_gym.agents.evaluate import model_path

        return _model(str(model_path(self.planner)))


def matrix(
    shields, humans, interactions, planners, seeds, max_episode_s: float = 180.0,
    population: str = "train", params=None,
) -> list[WorkUnit]:  # fmt: skip
    """Every combination, in a fixed order (settings outermost, then seeds, shields innermost,
    so that an interrupted run has all shields of the seeds it reached). ``params``: a function
    of the shield giving the ``params`` of each unit it runs in (a sweep,
    :func:`~ttc_gym.benchmarks.suite.sweep.sweep_params`); by default one unit at the defaults.
    """
    return [
        WorkUnit(
            shield,
            human,
            interaction,
            planner,
            int(seed),
            float(max_episode_s),
            population,
            variant,
        )
        for human, interaction, planner, seed, shield in itertools.product(
            humans, interactions, planners, seeds, shields
        )
        for variant in (params(shield) if params is not None else [()])
    ]


@functools.lru_cache(maxsize=8)
def _model(path: str):
    from ttc_gym.agents.evaluate import ModelPlanner  # needs the rl extra (sb3-contrib, torch)

    return ModelPlanner(path)


def run_unit(unit: WorkUnit) -> dict:
    """Run the unit's episode in a fresh env; returns its row (keys: :data:`COLUMNS`)."""
    from ttc_gym.agents.evaluate import episode_metrics
    from ttc_gym.agents.scripted import run_episode

    env = unit.make_env()
    try:
        info = run_episode(env, unit.make_planner(env), seed=unit.seed)
        sim_time = float(env.unwrapped.data.time)
    finally:
        env.close()
    values = {**info, **episode_metrics(info, sim_time), **asdict(unit)}
    values |= {"unit": unit.key, "sim_time_s": sim_time, "params": unit.params_text}
    return {name: _typed(values[name], kind) for name, kind in COLUMNS}


def _typed(value, kind: str):
    if kind == "float?":
        return None if value is None else float(value)
    return {"str": str, "int": int, "float": float, "bool": bool}[kind](value)
