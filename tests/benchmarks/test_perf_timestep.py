"""perf_timestep measures the physics at each timestep; what it measures must hold at the
default and at the 2 ms of the results recorded before it (its speeds belong to its own run)."""

import pytest
from ttc_gym.benchmarks import perf_timestep

from ttc_gym.sim.cell import CellConfig
from ttc_gym.sim.tick import SimConfig


def test_at_both_timesteps_the_arm_tracks_stops_in_time_and_tokens_stay_where_they_belong(capsys):
    values = sorted({5, SimConfig().substeps}, reverse=True)
    out = perf_timestep.main(
        ["--substeps", ",".join(map(str, values)), "--decisions", "3", "--repeat", "1",
         "--rest-s", "2"]
    )  # fmt: skip
    assert list(out) == values
    for r in out.values():
        assert r["lag_m"] < 3e-3 and r["off_line_m"] < 2e-3  # as the controller's test
        assert r["ticks_to_rest"] <= perf_timestep.STOP_TICKS  # at rest by the stopping time
        assert r["speed_after_stopping_time_mps"] < 5e-3 and r["creep_m"] < 1e-3
        assert r["landed_off_centre_m"] < CellConfig().pitch_m / 2  # in its compartment
        assert r["deepest_contact_m"] < 5e-3
        assert r["resting_drift_m"] < 1e-6
        assert r["sim_s_per_wall_s"] > 0
    assert out[values[0]]["speed_vs_first"] == 1.0
    printed = capsys.readouterr().out
    dt_ms = f"{1000 * SimConfig().timestep_s:.1f} |"  # the default's row
    assert "sim s/wall s" in printed and dt_ms in printed and "2.0 |" in printed


@pytest.mark.parametrize("text", ["0", "2,2", "x", "101", ""])
def test_bad_substeps_are_named_in_one_line(text, capsys):
    with pytest.raises(SystemExit) as exc:
        perf_timestep.main(["--substeps", text])
    assert exc.value.code == 2
    assert "--substeps takes distinct integers from 1 to 100" in capsys.readouterr().err
