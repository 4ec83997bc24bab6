"""``--sweep``: parsing and its errors, the units it makes (a value at the default is the default
unit), what reaches the env, the episodes.csv of before sweeps, and the frontier's numbers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ttc_gym.benchmarks.suite import report, store
from ttc_gym.benchmarks.suite.sweep import ENV_PARAMETERS, check_values, parse_sweep, sweep_params
from ttc_gym.benchmarks.suite.units import COLUMNS, WorkUnit, matrix

from ttc_gym.safety import ALL_SHIELD_NAMES, ISOParams, make_shield, shield_parameters
from ttc_gym.utils.stats import rate_ci95, rate_upper95

ALL = ["ttc", "iso", "fuzzy_iso", "none"]


def test_a_shield_parameter_applies_to_the_shields_that_take_it():
    s = parse_sweep("ttstop_s=0.25,0.5,1", ALL + ["ttc_scaled"])
    assert s.name == "shield.ttstop_s" and s.values == (0.25, 0.5, 1)
    assert s.shields == ("ttc", "ttc_scaled") and dict(s.defaults) == {
        "ttc": 0.5,
        "ttc_scaled": 0.5,
    }
    r = parse_sweep("reaction_time_s=0.3,0.7", ALL)
    assert r.shields == ("iso", "fuzzy_iso") and dict(r.defaults) == {"iso": 0.5, "fuzzy_iso": 0.5}
    v = parse_sweep("nominal_speed_mps=0.1,0.3", ALL)
    assert v.name == "env.nominal_speed_mps" and v.shields == tuple(ALL)
    assert dict(v.defaults) == dict.fromkeys(ALL, 0.2)
    # stopping_time_s is ISO's T_s and the arm's braking time: the prefix decides
    assert parse_sweep("env.stopping_time_s=0.1", ALL).shields == tuple(ALL)
    assert parse_sweep("shield.stopping_time_s=0.1", ALL).shields == ("iso", "fuzzy_iso")
    assert parse_sweep("stopping_time_s=0.1", ["ttc"]).name == "env.stopping_time_s"
    assert parse_sweep("speed_mode=directed,max", ["iso"]).values == ("directed", "max")
    assert parse_sweep("surface_distance=true,False", ["iso"]).values == (True, False)


@pytest.mark.parametrize(
    ("text", "shields", "needle"),
    [
        ("ttstop_s", ALL, "--sweep takes NAME=V1,V2,..., got 'ttstop_s'"),
        ("=1,2", ALL, "--sweep takes NAME=V1,V2,..."),
        ("ttstop_s=", ALL, "needs values V1,V2,... with none empty"),
        ("ttstop_s=0.3,,1", ALL, "needs values V1,V2,... with none empty"),
        ("ttstop_s=1,1.0", ALL, "repeats a value"),
        ("ttstop_s=0.3,nan", ALL, "--sweep ttstop_s: 'nan' is not a finite number"),
        ("stopping_time_s=0.1", ALL, "write shield.stopping_time_s or env.stopping_time_s"),
        ("reaction_time_s=0.3", ["ttc"], "a parameter of iso, fuzzy_iso, iso_scaled"),
        ("laser_m=1", ALL, "--sweep laser_m: unknown parameter; the run's shields take"),
        ("shield.nominal_speed_mps=1", ALL, "no shield of the run (ttc, iso, fuzzy_iso, none)"),
        ("env.ttstop_s=1", ALL, "env arguments that sweep: ['nominal_speed_mps'"),
        ("robot.ttstop_s=1", ALL, "a prefix must be shield. or env., got 'robot'"),
    ],
)
def test_a_bad_sweep_names_what_is_wrong_and_what_is_allowed(text, shields, needle):
    with pytest.raises(ValueError, match=None) as exc:
        parse_sweep(text, shields)
    assert needle in str(exc.value), str(exc.value)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("ttstop_s=0.5,-1", "--sweep ttstop_s=-1: ttstop_s must be a finite number > 0"),
        ("ttstop_s=0.5,fast", "--sweep ttstop_s='fast': ttstop_s must be a finite number > 0"),
        ("nominal_speed_mps=0.2,0", "--sweep nominal_speed_mps=0: nominal_speed_mps must be"),
        ("nominal_speed_mps=fast", "nominal_speed_mps takes a number, got 'fast'"),
        ("speed_mode=directed,sideways", "--sweep speed_mode='sideways'"),
        ("reaction_time_s=-0.1", "--sweep reaction_time_s=-0.1"),
    ],
)
def test_every_value_is_tried_before_anything_runs(text, needle):
    sweep = parse_sweep(text, ALL)
    with pytest.raises(ValueError) as exc:
        check_values(sweep)
    assert needle in str(exc.value), str(exc.value)


def test_check_values_accepts_good_values():
    for text in ("ttstop_s=0.25,1.5", "reaction_time_s=0.1,1", "nominal_speed_mps=0.1,0.5"):
        check_values(parse_sweep(text, ALL))


@pytest.mark.parametrize("name", ALL_SHIELD_NAMES)
def test_every_listed_parameter_is_one_the_shield_takes_with_its_default(name):
    from ttc_gym.benchmarks.suite.sweep import _default

    params = shield_parameters(name)
    assert "params" not in params and "fuzzy" not in params
    for p in params:
        value = _default(name, p)
        shield = make_shield(name, **{p: value})  # the default is accepted ...
        held = getattr(shield, p, None)
        held = getattr(shield.params, p) if held is None and hasattr(shield, "params") else held
        assert held == value or value is None, (name, p, value, held)
    with pytest.raises(ValueError, match="shield must be one of"):
        shield_parameters("laser")
    assert set(ISOParams.__dataclass_fields__) <= set(shield_parameters("iso"))


def test_the_units_of_several_sweeps_one_parameter_at_a_time():
    sweeps = [
        parse_sweep("ttstop_s=0.25,0.5,1", ["ttc", "iso"]),
        parse_sweep("nominal_speed_mps=0.2,0.4", ["ttc", "iso"]),
    ]
    # ttc: two off-default ttstop_s values, the default (ttstop_s 0.5 and speed 0.2 are both
    # it: once), speed 0.4; iso: the default (its point in the ttstop_s sweep), speed 0.4
    assert sweep_params(sweeps, "ttc") == [
        (("shield.ttstop_s", 0.25),),
        (),
        (("shield.ttstop_s", 1),),
        (("env.nominal_speed_mps", 0.4),),
    ]
    assert sweep_params(sweeps, "iso") == [(), (("env.nominal_speed_mps", 0.4),)]
    units = matrix(
        ["ttc", "iso"], ["coworker"], ["high"], ["nearest"], range(2), 8.0, "train",
        lambda s: sweep_params(sweeps, s),
    )  # fmt: skip
    assert len(units) == 2 * (4 + 2) and len({u.key for u in units}) == len(units)
    assert [u.seed for u in units[:6]] == [0] * 6  # seeds outer: a cut run has whole seeds
    plain = WorkUnit("ttc", "coworker", "high", "nearest", 0, 8.0)
    assert plain.key == "ttc/coworker/high/nearest/0/8.0/train"  # the key before sweeps
    assert units[1] == plain
    assert units[0].key == plain.key + "/shield.ttstop_s=0.25"
    with pytest.raises(ValueError, match="params must be a tuple of"):
        WorkUnit("ttc", "coworker", "high", "nearest", 0, 8.0, "train", (("ttstop_s", 1.0),))


def test_the_params_reach_the_shield_and_the_env():
    unit = WorkUnit(
        "iso", "coworker", "high", "nearest", 0, 8.0, "train",
        (("shield.reaction_time_s", 0.8), ("env.nominal_speed_mps", 0.35)),
    )  # fmt: skip
    env = unit.make_env()
    try:
        base = env.unwrapped
        assert base.cell.shield.params.reaction_time_s == 0.8
        assert base.cell.controller.cfg.nominal_speed_mps == 0.35
    finally:
        env.close()


def test_an_episodes_csv_from_before_sweeps_is_read_as_at_the_defaults(tmp_path):
    names = [n for n, _ in COLUMNS]
    assert names[-1] == "params"
    row = {n: "" for n in names[:-1]}
    row |= {"unit": "ttc/coworker/high/nearest/0/8.0/train", "shield": "ttc", "seed": "0"}
    values = {"str": "x", "int": "1", "float": "0.5", "bool": "True", "float?": ""}
    cells = [row[n] or values[k] for n, k in COLUMNS[:-1]]
    path = tmp_path / "episodes.csv"
    old = ",".join(names[:-1]) + "\n" + ",".join(cells) + "\n" + ",".join(cells[:5])  # torn
    path.write_text(old)
    s = store.EpisodeStore(path)
    rows = s.load()
    assert list(rows) == ["ttc/coworker/high/nearest/0/8.0/train"]
    got = rows["ttc/coworker/high/nearest/0/8.0/train"]
    assert got["params"] == "" and got["seed"] == 0 and got["shield"] == "ttc"
    text = path.read_text()
    assert text.splitlines()[0] == ",".join(names) and len(text.splitlines()) == 2
    s.append({**got, "unit": "other"})  # appended rows fit the rewritten header
    s.close()
    assert len(store.EpisodeStore(path).load()) == 2


def _row(shield, params, seed, tpm, sep, contacts=0, arm=0):
    base = dict.fromkeys((n for n, k in COLUMNS if k in ("float", "float?")), 0.0)
    base |= dict.fromkeys((n for n, k in COLUMNS if k == "int"), 0)
    return base | {
        "shield": shield, "params": params, "seed": seed, "human": "coworker",
        "interaction": "high", "planner": "nearest", "targets_per_min": tpm,
        "min_separation_moving_m": sep, "contacts_moving": contacts, "arm_contacts_moving": arm,
        "completion_time_s": 100.0,
    }  # fmt: skip


def test_the_frontier_points_are_the_means_of_their_rows():
    sweeps = [parse_sweep("ttstop_s=0.25,0.5", ["ttc", "iso"])]
    rows = [
        _row("ttc", "shield.ttstop_s=0.25", 0, 16.0, 0.10, contacts=1),
        _row("ttc", "shield.ttstop_s=0.25", 1, 14.0, 0.20),
        _row("ttc", "", 0, 12.0, 0.30),
        _row("ttc", "", 1, 13.0, 0.40, arm=2),
        _row("iso", "", 0, 11.0, 0.50),
        _row("iso", "", 1, 11.0, 0.50),
        _row("ttc", "env.nominal_speed_mps=0.4", 0, 99.0, 9.0),  # another sweep's: not here
    ]
    doc = report.sweep_summary(rows, sweeps)
    (entry,) = doc["sweeps"]
    pts = {(p["shield"], p["value"]): p for p in entry["points"]}
    assert list(pts) == [("ttc", 0.25), ("ttc", 0.5), ("iso", None)]
    low, default, iso = pts["ttc", 0.25], pts["ttc", 0.5], pts["iso", None]
    assert low["targets_per_min"]["mean"] == 15.0 and default["targets_per_min"]["mean"] == 12.5
    assert math.isclose(low["min_separation_moving_m"]["mean"], 0.15)
    assert low["contacts_moving"] == 1 and low["episodes_with_person_contact_moving"] == 1
    assert low["person_contact_rate_moving"]["mean"] == 0.5
    assert default["person_contact_rate_moving"]["mean"] == 0.5  # the arm counts too
    rate = iso["person_contact_rate_moving"]  # 0 in 2: [0, 1 - 0.025 ** (1 / 2)]
    assert rate["mean"] == 0.0 and rate["ci95"][0] == 0.0
    assert math.isclose(rate["ci95"][1], 1 - 0.025**0.5)
    text = report.sweep_markdown(doc, "t")
    assert "## shield.ttstop_s = 0.25, 0.5" in text and "| iso | default | 2 |" in text


def _binom_cdf(k, n, p):
    return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 60).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_the_rate_interval_is_clopper_pearson(kn):
    """Against the binomial tails by brute force: at the bounds the tail is 2.5 %."""
    k, n = kn
    ci = rate_ci95(k, n)
    lo, hi = ci["ci95"]
    assert ci["mean"] == k / n and 0.0 <= lo <= k / n <= hi <= 1.0
    if k < n:
        assert math.isclose(_binom_cdf(k, n, hi), 0.025, abs_tol=1e-7)
        assert hi >= rate_upper95(k, n)  # two-sided 97.5 % bound above the one-sided 95 %
    else:
        assert hi == 1.0
    if k > 0:
        assert math.isclose(1 - _binom_cdf(k - 1, n, lo), 0.025, abs_tol=1e-7)
    else:
        assert lo == 0.0
    assert rate_ci95(0, 0) is None
    with pytest.raises(ValueError, match="need integers 0 <= k <= n"):
        rate_ci95(3, 2)


def test_env_parameters_are_arguments_of_the_env():
    import inspect

    from ttc_gym.envs.tray_collab import TrayCollabEnv

    signature = inspect.signature(TrayCollabEnv.__init__).parameters
    for name in ENV_PARAMETERS:
        assert np.isfinite(signature[name].default), name
