"""``ttc-gym bench --sweep NAME=V1,V2,...``: the matrix once per value of one parameter.

A sweep varies one parameter at a time, every other one at its default:

- a **shield parameter** (:func:`~ttc_gym.safety.shield_parameters`: ``ttstop_s`` of the TTC
  shields, ISO/TS 15066's ``reaction_time_s`` or ``stopping_time_s`` of the ISO family, a
  sphere radius, a scaled shield's ``floor`` ...) is varied for the shields of the run that take
  it; the others run once at their defaults, as the reference points the curves are read
  against;
- an **env argument** of :data:`ENV_PARAMETERS` (``nominal_speed_mps``, the arm's
  ``stopping_time_s``, the sensor's noise or latency ...) is varied for every shield.

``NAME`` may say which it is, ``shield.NAME`` or ``env.NAME``; it must where both have it
(``stopping_time_s``: ISO's braking term T_s, or the arm controller's braking time). Given
several times, ``--sweep`` runs each parameter's values in turn (not their product). A value is
a number, or text for a text parameter (``speed_mode=directed,max``); every value is tried
before anything runs (a shield is built with it, an env made with it). A value equal to the
default is the run at the defaults: its episodes are the same units (and rows) as a run without
``--sweep``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ttc_gym.safety import shield_defaults, shield_parameters

__all__ = ["ENV_PARAMETERS", "Sweep", "parse_sweep", "parse_value", "sweep_params"]

ENV_PARAMETERS: tuple[str, ...] = (
    "nominal_speed_mps",
    "stopping_time_s",
    "sensor_noise_std_m",
    "sensor_latency_s",
    "wait_s",
    "moving_threshold_mps",
    "substeps",
    "joint_friction",
)
"""The ``TrayCollab-v0`` arguments a sweep can vary (the cell's numbers that an integrator sets,
and the physics: substeps per tick, the Gen3's joint friction of the results recorded before;
the task's layout and the human are chosen with the bench's own options)."""


_NO_DEFAULT = object()


def _env_defaults() -> dict[str, object]:
    """``TrayCollab-v0``'s arguments and their defaults, from its signature."""
    import inspect

    from ttc_gym.envs.tray_collab import TrayCollabEnv

    params = inspect.signature(TrayCollabEnv.__init__).parameters
    return {n: p.default for n, p in params.items() if n != "self"}


def _default(shield: str | None, name: str):
    """The default of a shield's parameter (``shield``) or of an env argument (None)."""
    if shield is None:
        return _env_defaults()[name]
    return shield_defaults(shield).get(name, _NO_DEFAULT)


@dataclass(frozen=True)
class Sweep:
    """One swept parameter: ``name`` qualified (``shield.ttstop_s`` or ``env.nominal_speed_mps``),
    its values in the order given, and the run's shields it applies to."""

    name: str
    values: tuple
    shields: tuple[str, ...]
    defaults: tuple[tuple[str, object], ...] = ()
    """(shield, its default value of the parameter) for the shields it applies to."""

    @property
    def label(self) -> str:
        """The bare name, as a user writes it."""
        return self.name.split(".", 1)[1]

    def params(self, shield: str, value) -> tuple[tuple[str, object], ...]:
        """The unit's ``params`` for ``shield`` at ``value``: ``()`` at the default value, so
        that the point is the unit a run at the defaults has (its rows are shared)."""
        default = dict(self.defaults).get(shield, _NO_DEFAULT)
        if type(value) is not bool and type(default) is not bool and value == default:
            return ()
        return ((self.name, value),)


def parse_value(text: str):
    """A number if the text reads as one (an integer stays an integer), ``True`` / ``False``,
    else the text."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            value = kind(text)
        except ValueError:
            continue
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{text!r} is not a finite number")
        return value
    return text


def parse_sweep(text: str, shields: list[str]) -> Sweep:
    """``NAME=V1,V2,...`` for a run of ``shields``; ``ValueError`` saying what is wrong and what
    is allowed. The values are not tried here (:func:`check_values` does)."""
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ValueError(f"--sweep takes NAME=V1,V2,..., got {text!r}")
    scope, dot, bare = name.partition(".")
    if not dot:
        scope, bare = "", name
    elif scope not in ("shield", "env"):
        raise ValueError(f"--sweep {name}: a prefix must be shield. or env., got {scope!r}")
    takers = tuple(s for s in shields if bare in shield_parameters(s))
    allowed_shield = sorted({p for s in shields for p in shield_parameters(s)})
    if scope == "":
        if takers and bare in ENV_PARAMETERS:
            raise ValueError(
                f"--sweep {bare} is both a shield parameter (of {', '.join(takers)}) and an env "
                f"argument: write shield.{bare} or env.{bare}"
            )
        scope = "shield" if takers else "env" if bare in ENV_PARAMETERS else ""
    if scope == "shield" and not takers:
        raise ValueError(
            f"--sweep {name}: no shield of the run ({', '.join(shields)}) takes {bare!r}; "
            f"their parameters: {allowed_shield}"
        )
    if scope == "env" and bare not in ENV_PARAMETERS:
        raise ValueError(f"--sweep {name}: env arguments that sweep: {list(ENV_PARAMETERS)}")
    if scope == "":
        from ttc_gym.safety import ALL_SHIELD_NAMES

        others = [s for s in ALL_SHIELD_NAMES if bare in shield_parameters(s)]
        where = f"a parameter of {', '.join(others)}, none of them in --shields; " if others else ""
        raise ValueError(
            f"--sweep {name}: {where or 'unknown parameter; '}the run's shields take "
            f"{allowed_shield}, the env {list(ENV_PARAMETERS)}"
        )
    items = [v.strip() for v in rest.split(",")]
    if not rest.strip() or any(not v for v in items):
        raise ValueError(f"--sweep {name} needs values V1,V2,... with none empty, got {rest!r}")
    try:
        values = tuple(parse_value(v) for v in items)
    except ValueError as exc:
        raise ValueError(f"--sweep {name}: {exc}") from None
    if len(set(values)) != len(values):
        raise ValueError(f"--sweep {name} repeats a value: {rest!r}")
    applies = takers if scope == "shield" else tuple(shields)
    defaults = tuple((s, _default(s if scope == "shield" else None, bare)) for s in applies)
    return Sweep(f"{scope}.{bare}", values, applies, defaults)


def check_values(sweep: Sweep) -> None:
    """Build each shield the sweep applies to with each value (a shield parameter), or make the
    env with it (an env argument): ``ValueError`` naming the first value that does not fit."""
    from ttc_gym.safety import make_shield

    for value in sweep.values:
        try:
            if sweep.name.startswith("shield."):
                for shield in sweep.shields:
                    make_shield(shield, **{sweep.label: value})
            else:
                _try_env(sweep.label, value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--sweep {sweep.label}={value!r}: {exc}") from None


def _try_env(name: str, value) -> None:
    """Check the env's arguments with ``name`` at ``value``, every other at its default."""
    import inspect

    from ttc_gym.envs import config

    if isinstance(value, str):
        raise ValueError(f"{name} takes a number, got {value!r}")
    defaults = _env_defaults()
    config.build(**{n: defaults[n] for n in inspect.signature(config.build).parameters}
                 | {name: value})  # fmt: skip


def sweep_params(sweeps: list[Sweep], shield: str) -> list[tuple[tuple[str, object], ...]]:
    """The ``params`` of every unit ``shield`` runs in: one per value of each sweep that applies
    to it, and the defaults (``()``) once if a sweep does not (its reference point there)."""
    out: list[tuple[tuple[str, object], ...]] = []
    for sweep in sweeps:
        cases = [sweep.params(shield, v) for v in sweep.values] if shield in sweep.shields else [()]
        out += [c for c in cases if c not in out]
    return out or [()]
