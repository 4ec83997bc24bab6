"""perf_cell runs and reports a ratio for each shield (the speed itself is not asserted
here: timings belong to the benchmark's own run, not to CI)."""

import mujoco
import numpy as np
import pytest
from ttc_gym.benchmarks import perf_cell

from ttc_gym.sim.tick import SimConfig


def test_reports_step_tick_and_ratio(capsys):
    results = perf_cell.main(["--ticks", "20", "--repeat", "1", "--sphere-set", "effector"])
    tokens = results.pop("tokens")
    kernels, python_tick = results.pop("kernels"), results.pop("python_tick")
    halves = results.pop("halves")
    assert kernels["kernels_s"] > 0 and python_tick["tick_s"] > 0 and halves["tick_s"] > 0
    assert kernels["tick_vs_kernels"] == results["ttc/effector"]["tick_s"] / kernels["kernels_s"]
    assert set(results) == {"ttc/effector", "iso/effector", "fuzzy_iso/effector"}
    assert tokens["share"] == 1.0 - tokens["empty_step_s"] / tokens["step_s"]
    assert tokens["awake_trees"] == 1  # the timed segment starts with the tokens asleep
    assert tokens["settle_step_s"] > 0 and tokens["empty_settle_step_s"] > 0
    for r in results.values():
        assert r["step_s"] > 0 and r["tick_s"] > 0
        assert r["substeps"] == SimConfig().substeps
        assert r["ratio"] == r["tick_s"] / (r["substeps"] * r["step_s"])
    out = capsys.readouterr().out
    assert "tick / raw substeps" in out
    assert "raw mj_step with the 24 resting tokens asleep" in out
    assert "while they settle after a reset" in out
    assert f"{SimConfig().substeps} substeps per 10 ms tick" in out
    assert "(one compiled call); with the shield and Algorithm 1 in Python between" in out
    assert "its physics kernels alone, back to back" in out


def test_takes_the_substeps_and_names_a_bad_value(capsys):
    results = perf_cell.main(
        ["--ticks", "5", "--repeat", "1", "--sphere-set", "effector", "--substeps", "5"]
    )
    assert {r["substeps"] for k, r in results.items() if k not in ("tokens", "kernels")} == {5}
    assert "timestep 2 ms, 5 substeps" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        perf_cell.main(["--substeps", "0"])
    assert exc.value.code == 2
    assert "substeps must be an integer from 1 to 100" in capsys.readouterr().err


def test_both_sets_report_the_whole_body_ratio(capsys):
    results = perf_cell.main(["--ticks", "10", "--repeat", "1"])
    for shield in ("ttc", "iso", "fuzzy_iso"):
        whole, effector = results[f"{shield}/whole_body"], results[f"{shield}/effector"]
        assert whole["vs_effector"] == whole["tick_s"] / effector["tick_s"]
    assert "whole-body tick / effector tick" in capsys.readouterr().out


def test_the_whole_body_rows_include_the_numpy_decision_and_each_rounds_ratio():
    results = perf_cell.main(["--ticks", "5", "--repeat", "2"])
    for shield in ("ttc", "iso", "fuzzy_iso"):
        whole, numpy = results[f"{shield}/whole_body"], results[f"{shield}/whole_body/numpy"]
        assert len(whole["vs_effector_rounds"]) == 2
        assert numpy["vs_effector"] == numpy["tick_s"] / results[f"{shield}/effector"]["tick_s"]


def test_the_numpy_row_decides_without_the_twin_and_the_same(monkeypatch):
    from ttc_gym.sim.compiled_sets import CompiledSets

    calls = []
    decide = CompiledSets.decide
    monkeypatch.setattr(CompiledSets, "decide", lambda *a: calls.append(1) or decide(*a))
    twin = perf_cell._Bench("iso", "whole_body", 30, 2, compiled=True)
    assert not calls and twin.cell._whole is not None  # decided inside the compiled tick
    halves = perf_cell._Bench("iso", "whole_body", 30, 2, compiled=True, halves=True)
    assert calls and halves.cell._whole is None  # the twin, called between the two halves
    calls.clear()
    numpy = perf_cell._Bench("iso", "whole_body", 30, 2, compiled=False)
    assert not calls and numpy.cell._whole is None
    # the same commands, tick for tick
    assert np.array_equal(twin.ctrl, numpy.ctrl) and np.array_equal(halves.ctrl, numpy.ctrl)


def test_the_empty_cell_has_no_tokens_and_records_its_own_commands():
    empty = perf_cell._Bench("ttc", "effector", 10, 2, tokens=0)
    names = [empty.cell.model.body(i).name for i in range(empty.cell.model.nbody)]
    assert not [n for n in names if n.startswith("token_")]
    assert empty.ctrl.shape == (10, empty.cell.model.nu)
    assert empty.settle[0].shape == (perf_cell.SETTLE_TICKS, empty.cell.model.nu)


def test_the_settled_start_is_the_state_the_ticks_start_from():
    """The raw replay starts where the timed ticks start: the settled state after a reset, the
    tokens asleep (awake right after the reset), and replaying the segment's commands from it
    reaches the ticks' own end state."""
    bench = perf_cell._Bench("ttc", "effector", 20, 1)
    m, cell = bench.cell.model, bench.cell
    assert bench.reset.ntree_awake > 1 and bench.start.ntree_awake == 1
    perf_cell._settle(cell)
    assert np.array_equal(cell.data.qpos, bench.start.qpos)
    perf_cell._run_ticks(cell, 20)
    mujoco.mj_copyData(bench.raw, m, bench.start)
    bench._replay((bench.ctrl, bench.mocap_pos, bench.mocap_quat))
    assert np.array_equal(bench.raw.qpos, cell.data.qpos)


def test_the_kernels_replay_is_the_ticks_trajectory_and_refuses_a_python_cell():
    """Replaying the ticks' compiled kernels with the hands and speeds they had reaches the
    ticks' end state bit for bit (kernels() raises otherwise), twice over; a cell on its Python
    tick has no kernels to replay."""
    bench = perf_cell._Bench("ttc", "effector", 25, 1)
    assert len(bench.published) == 25 and any(s > 0 for _, s in bench.published)
    assert bench.kernels() > 0 and bench.kernels() > 0
    assert np.array_equal(bench.cell.data.qpos, bench.end_qpos)
    python = perf_cell._Bench("ttc", "effector", 5, 1, python_tick=True)
    assert not python.cell.compiled
    with pytest.raises(ValueError, match="compiled tick"):
        python.kernels()
