"""The chapter's mathematics: time to contact, ISO/TS 15066, Fuzzy ISO, shields, Algorithm 1.

Pure NumPy (no MuJoCo, no Gymnasium), so that the same code runs in a robot's control loop.
"""

from ttc_gym.safety.fuzzy import (
    DEFAULT_FUZZY_ISO,
    FuzzyRule,
    FuzzyVariable,
    MamdaniSystem,
    Trapezoid,
    fuzzy_alpha,
    fuzzy_iso_system,
)
from ttc_gym.safety.iso import (
    SPEED_MODES,
    ISOParams,
    directed_speeds,
    protective_distance,
    separation_distance,
    simplified_protective_distance,
)
from ttc_gym.safety.monitor import BatchSafetyMonitor, MonitorEvent, MonitorOutput, SafetyMonitor
from ttc_gym.safety.registry import (
    ALL_SHIELD_NAMES,
    make_shield,
    shield_defaults,
    shield_parameters,
)
from ttc_gym.safety.scaled import SCALED_SHIELD_NAMES
from ttc_gym.safety.scaling import iso_speed_scale, ttc_speed_scale
from ttc_gym.safety.shields import (
    SHIELD_NAMES,
    BatchDecision,
    FuzzyISOShield,
    ISOShield,
    NoShield,
    Shield,
    ShieldDecision,
    TTCShield,
)
from ttc_gym.safety.spheres import PairResult, SphereSet, min_distance, min_time_to_contact
from ttc_gym.safety.ttc import time_to_contact, time_to_contact_pair

__all__ = [
    "ALL_SHIELD_NAMES",
    "DEFAULT_FUZZY_ISO",
    "SCALED_SHIELD_NAMES",
    "SHIELD_NAMES",
    "SPEED_MODES",
    "BatchDecision",
    "BatchSafetyMonitor",
    "FuzzyISOShield",
    "FuzzyRule",
    "FuzzyVariable",
    "ISOParams",
    "ISOShield",
    "MamdaniSystem",
    "MonitorEvent",
    "MonitorOutput",
    "NoShield",
    "PairResult",
    "SafetyMonitor",
    "Shield",
    "ShieldDecision",
    "SphereSet",
    "TTCShield",
    "Trapezoid",
    "directed_speeds",
    "fuzzy_alpha",
    "fuzzy_iso_system",
    "iso_speed_scale",
    "make_shield",
    "min_distance",
    "min_time_to_contact",
    "protective_distance",
    "separation_distance",
    "shield_defaults",
    "shield_parameters",
    "simplified_protective_distance",
    "time_to_contact",
    "time_to_contact_pair",
    "ttc_speed_scale",
]
