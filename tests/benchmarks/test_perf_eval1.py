"""perf_eval1: the bare reference is the same simulation as Evaluation I, run for run, under
each reading of the chapter the reference writes out, and the check catches a reference that
is not (the speed itself belongs to the benchmark's own run, not to CI)."""

import dataclasses

import numpy as np
import pytest
from ttc_gym.benchmarks import perf_eval1

from ttc_gym.sim.two_spheres import PRESETS

RUNS = 60


@pytest.mark.parametrize(
    "change",
    [
        {},  # the paper preset: magnitudes, surfaces
        {"speed_mode": "directed", "distance": "centre", "final_distance": "centre"},
        {"speed_mode": "directed_clamped", "noise_on": "both"},
    ],
)
def test_the_bare_reference_gives_every_run_what_evaluation_i_gives(change):
    cfg = dataclasses.replace(PRESETS["paper"], **change)
    library = perf_eval1.evaluation_i(cfg, RUNS, seed=3)
    bare = perf_eval1.bare_evaluation_i(cfg, RUNS, seed=3)
    perf_eval1.check_same(library, bare)  # raises where a run differs
    stopped = np.concatenate([library[k][m].stopped for k in library for m in library[k]])
    assert stopped.any()  # runs reach their stops (the criteria decide something)


def test_a_reference_that_is_not_the_same_simulation_is_caught():
    cfg = PRESETS["paper"]
    library = perf_eval1.evaluation_i(cfg, RUNS, seed=3)
    late = dataclasses.replace(cfg, ttstop_s=0.45)  # TTC stops a little later
    bare = perf_eval1.bare_evaluation_i(late, RUNS, seed=3)
    with pytest.raises(AssertionError, match="ttc: time moving differs"):
        perf_eval1.check_same(library, bare)


def test_main_prints_the_ratio_and_names_a_bad_value(capsys):
    result = perf_eval1.main(["--runs", "20", "--repeat", "1"])
    assert result["ratio"] == result["library_s"] / result["bare_s"]
    assert 0 < result["draws_s"] < result["bare_s"]
    assert "a bare vectorised NumPy reference" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        perf_eval1.main(["--runs", "0"])
    assert exc.value.code == 2
    assert "--runs and --repeat must be >= 1, got 0" in capsys.readouterr().err
