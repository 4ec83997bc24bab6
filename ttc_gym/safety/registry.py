"""Every shield by name: the stop-only ones of :mod:`~ttc_gym.safety.shields` and the
speed-scaling ones of :mod:`~ttc_gym.safety.scaled` (built on the former), one registry above
both."""

from __future__ import annotations

from ttc_gym.safety.iso import ISOParams
from ttc_gym.safety.scaled import SCALED, SCALED_SHIELD_NAMES
from ttc_gym.safety.shields import SHIELD_NAMES, STOP_SHIELDS, ISOShield, Shield

__all__ = ["ALL_SHIELD_NAMES", "make_shield", "shield_defaults", "shield_parameters"]

ALL_SHIELD_NAMES: tuple[str, ...] = SHIELD_NAMES + SCALED_SHIELD_NAMES
"""Every shield by name: the four stop-only ones, then the speed-scaling ones."""


def _shield_class(name: str) -> type[Shield]:
    try:
        return STOP_SHIELDS[name] if name in STOP_SHIELDS else SCALED[name]
    except (KeyError, TypeError):
        names = ", ".join(map(repr, (*SHIELD_NAMES, *SCALED)))
        raise ValueError(f"shield must be one of {names}, got {name!r}") from None


def shield_defaults(name: str) -> dict[str, object]:
    """The scalar keyword parameters the shield called ``name`` takes, with their defaults
    (what ``make_shield(name, ...)`` and ``gym.make(..., shield_params=...)`` accept, and what
    ``ttc-gym bench --sweep`` can vary): its constructor's and its bases', with the fields of
    :class:`~.iso.ISOParams` for the ISO family, without the object-valued ones (``params``,
    ``fuzzy``). ``ValueError`` for an unknown name."""
    cls = _shield_class(name)
    out: dict[str, object] = {}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None or klass is object:
            continue
        code = init.__code__  # its named parameters, without *args and **kwargs
        positional = code.co_varnames[1 : code.co_argcount]
        keyword = code.co_varnames[code.co_argcount : code.co_argcount + code.co_kwonlyargcount]
        given = dict(zip(positional[::-1], (init.__defaults__ or ())[::-1], strict=False))
        given |= init.__kwdefaults__ or {}
        for n in (*positional, *keyword):
            out.setdefault(n, given.get(n))  # the most derived class's default
    if issubclass(cls, ISOShield):
        for n, f in ISOParams.__dataclass_fields__.items():
            out.setdefault(n, f.default)
    return {n: v for n, v in out.items() if n not in ("params", "fuzzy")}


def shield_parameters(name: str) -> tuple[str, ...]:
    """The names of :func:`shield_defaults`, in order."""
    return tuple(shield_defaults(name))


def make_shield(name: str, **params) -> Shield:
    """Build a shield by name: ``"ttc"``, ``"iso"``, ``"fuzzy_iso"`` or ``"none"``, or a
    speed-scaling one, ``"ttc_scaled"``, ``"iso_scaled"``, ``"fuzzy_iso_scaled"``
    (:mod:`~ttc_gym.safety.scaled`).

    Keyword arguments go to the shield's constructor (for instance ``ttstop_s=0.5`` for TTC,
    ``reaction_time_s=0.3, speed_mode="directed_clamped"`` for ISO).

    Raises:
        ValueError: an unknown name (the message lists the valid ones) or an invalid parameter.
    """
    cls = _shield_class(name)
    try:
        return cls(**params)
    except TypeError as exc:
        raise ValueError(f"invalid parameter for shield {name!r}: {exc}") from None
