"""Work units: validation, the matrix's order, and run_unit's rows (typed, consistent, seeded)."""

import math

import pytest
from ttc_gym.benchmarks.suite.units import COLUMNS, WorkUnit, matrix, run_unit

SHORT = 12.0  # simulated seconds: a few decisions, enough for the rows to differ by seed


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("shield", "laser", "shield must be one of"),
        ("human", "robot", "human must be one of"),
        ("human", "replay:/no/such.csv", "does not exist"),
        ("interaction", "extreme", "interaction must be one of"),
        ("planner", "greedy", "planner must be one of"),
        ("planner", "/no/model.zip", "planner must be one of"),
        ("seed", -1, "seed must be an integer >= 0"),
        ("max_episode_s", 0.0, r"max_episode_s must be a number of seconds in \[0.01, 86400"),
    ],
)
def test_bad_fields_name_the_field_and_the_value(field, value, needle):
    kwargs = {"shield": "ttc", "human": "coworker", "interaction": "high", "planner": "nearest"}
    kwargs |= {"seed": 0, field: value}
    with pytest.raises(ValueError, match=needle) as err:
        WorkUnit(**kwargs)
    assert repr(value) in str(err.value) or str(value) in str(err.value)


def test_matrix_is_the_product_with_the_shields_innermost():
    units = matrix(["ttc", "iso"], ["coworker", "replay"], ["low"], ["nearest"], range(5, 8))
    assert len(units) == 2 * 2 * 1 * 1 * 3
    assert len({u.key for u in units}) == len(units)
    assert [u.shield for u in units[:4]] == ["ttc", "iso", "ttc", "iso"]
    assert [u.seed for u in units[:4]] == [5, 5, 6, 6]
    assert units[0].setting == ("coworker", "low", "nearest")
    assert units[-1].setting == ("replay", "low", "nearest")


def test_a_row_is_typed_consistent_and_depends_on_the_unit_alone():
    unit = WorkUnit("ttc", "coworker", "high", "random", 3, SHORT)
    row = run_unit(unit)
    assert list(row) == [name for name, _ in COLUMNS]
    assert row["unit"] == unit.key and row["seed"] == 3 and row["shield"] == "ttc"
    assert row == run_unit(unit)  # a fresh env, the same episode
    minutes = row["sim_time_s"] / 60
    filled = row["targets_filled_robot"] + row["targets_filled_human"]
    assert math.isclose(row["targets_per_min"], filled / minutes)
    assert math.isclose(row["time_moving_frac"], row["time_moving_s"] / row["sim_time_s"])
    assert row["sim_time_s"] >= SHORT - 1e-6 or row["terminated"]
    for name, kind in COLUMNS:
        want = {"str": str, "int": int, "float": float, "bool": bool}.get(kind, (float, type(None)))
        assert isinstance(row[name], want), name
    other = run_unit(WorkUnit("ttc", "coworker", "high", "random", 4, SHORT))
    assert other != row
