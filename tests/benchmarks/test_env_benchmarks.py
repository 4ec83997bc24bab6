"""perf_env and contacts_eval run end to end on tiny settings (their numbers belong to their own
runs; the 200-episode contact goal is the slow test at the bottom)."""

import json

import pytest
from ttc_gym.benchmarks import contacts_eval, perf_env

from ttc_gym.sim.tick import SimConfig


def test_perf_env_reports_rates_and_ratios(capsys):
    r = perf_env.main(["--decisions", "3", "--repeat", "1", "--async-steps", "0"])
    assert r["decisions_per_s"] > 0 and r["sim_s_per_wall_s"] > 0
    assert r["ratio"] == r["tick_s"] / r["raw_tick_s"] and r["pusher_ratio"] > 0
    for x in (r, r["awake"], r["blind"], r["fine"]):  # the human model's share of the wall time
        assert 0 < x["human_frac"] < 1
        # the physics timed inside the env's ticks, against the same ticks bare: of that order;
        # the compiled tick's calls inside them too (they do the physics and a little more)
        assert 0.2 < x["physics_in_env_ratio"] < 10 and 0.2 < x["kernels_in_env_ratio"] < 10
    assert r["substeps"] == SimConfig().substeps and r["fine"]["substeps"] == 5
    out = capsys.readouterr().out
    assert "Pusher-v5" in out and "the human model, with every tick" in out
    assert "coworker:blind" in out
    # the env as a user gets it against every tick in Python, both timed from the same seed
    for x in (r, r["awake"], r["fine"]):
        assert 0.5 < x["looped_frac"] < 1 and x["single_tick_s"] > 0
        assert x["single_ratio"] == x["single_tick_s"] / x["raw_tick_s"]
    assert r["blind"]["looped_frac"] == 0.0  # the open-loop co-worker ticks in Python
    loops = r["loop_vs_single"]
    assert len(loops["ratios"]) == 3 and loops["median"] == sorted(loops["ratios"])[1]
    assert "runs of ordinary ticks in one compiled call against a call a tick" in out
    assert f"the default {SimConfig().substeps} substeps against 5, same run:" in out
    # the compiled tick against the cell's Python tick, in alternating pairs of rounds
    pairs = r["compiled_vs_python"]
    assert r["compiled"] and len(pairs["ratios"]) == 3 and all(x > 0 for x in pairs["ratios"])
    assert pairs["median"] == sorted(pairs["ratios"])[1]
    assert "the cell's compiled tick against its Python tick" in out
    assert "the compiled tick's calls (the physics, the TCP, the shield and Algorithm 1" in out


@pytest.mark.parametrize("compiled", [False, True])
def test_a_timer_times_the_cells_calls_and_is_taken_away(compiled):
    """While a round is timed the cell's calls go through the stand-in: MuJoCo's physics calls
    on the Python tick (the stand-in for the module the cell calls), the two compiled physics
    halves on the compiled one (the stand-in for the cell's own). The stand-in hands every call
    to the target's own functions (the same state as without it) and times them, and the cell
    has its module and its halves back afterwards."""
    import mujoco

    from ttc_gym.sim import cell as cell_module
    from ttc_gym.sim.cell import Cell

    states = []
    for timed in (False, True):
        c = Cell("ttc")
        c.compiled = compiled
        c.move_to([0.5, 0.1, 0.2])
        own = (c._begin, c._finish)
        if not timed:
            timer = perf_env._Timed(mujoco, perf_env.PHYSICS_CALLS)  # not put in place
        elif compiled:
            timer = perf_env._timing_kernels(c)
        else:
            timer = cell_module.mujoco = perf_env._Timed(mujoco, perf_env.PHYSICS_CALLS)
        try:
            for _ in range(20):
                c.tick([0.85, 0.22, 0.12], [0.0, 0.0, 0.0])
        finally:
            cell_module.mujoco = mujoco
            c._link()
        states.append(c.data.qpos.copy())
        assert (timer.seconds > 0) == timed
        # the halves bound again: the same functions (a compiled one is a partial of its kernel)
        assert [getattr(f, "func", f) for f in (c._begin, c._finish)] == [
            getattr(f, "func", f) for f in own
        ]
    assert (states[0] == states[1]).all()
    perf_env.env_vs_raw("ttc", 1, 1, seed=3)
    assert cell_module.mujoco is mujoco


def test_a_seed_runs_every_round_on_the_same_stretch_of_episode(capsys):
    once, twice = (perf_env.env_vs_raw("ttc", 2, n, seed=2) for n in (1, 2))
    assert once["sim_s"] == twice["sim_s"] > 0  # the best of two rounds: the same stretch
    assert perf_env.env_vs_raw("ttc", 2, 1, seed=1)["sim_s"] != once["sim_s"]
    with pytest.raises(SystemExit) as exc:
        perf_env.main(["--seed", "-1"])
    assert exc.value.code == 2 and "--seed must be >= 0, got -1" in capsys.readouterr().err


def test_lockstep_bound_by_hand():
    """Steps of 1 or 3 s, half each: two envs in lockstep wait max(X1, X2), 1 s with
    probability 1/4 and 3 s with 3/4, E = 2.5 s, for 2 E[X] = 4 s of work: 1.6x. Equal steps
    lose nothing (2x)."""
    assert perf_env.lockstep_bound([1.0, 3.0], 2) == pytest.approx(1.6)
    assert perf_env.lockstep_bound([2.0, 2.0, 2.0], 2) == pytest.approx(2.0)
    assert perf_env.lockstep_bound([1.0, 3.0], 1) == pytest.approx(1.0)


def test_contacts_eval_writes_json_and_table(tmp_path):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "8", "--out", str(tmp_path)]
    )
    data = json.loads((tmp_path / "contacts_eval.json").read_text())
    assert data["settings"] == doc["settings"] and list(data["settings"]) == ["coworker/high"]
    table = data["settings"]["coworker/high"]
    assert set(table) == set(contacts_eval.SHIELDS)
    for row in table.values():  # hand and arm apart, the fluency metrics, the person's events
        assert {"arm_contacts_moving", "mean_min_separation_m", "startles", "lapses"} <= set(row)
        assert 0 <= row["concurrent_activity_frac"] <= 1
    md = (tmp_path / "contacts_eval.md").read_text()
    assert "## coworker/high" in md and "| ttc |" in md


def test_contacts_eval_takes_several_humans_levels_and_shields(tmp_path):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "4", "--out", str(tmp_path),
         "--humans", "coworker,coworker:blind", "--interaction", "low,high", "--shields", "ttc",
         "--planner", "nearest", "--population", "test"]
    )  # fmt: skip
    assert sorted(doc["settings"]) == [
        "coworker/high", "coworker/low", "coworker:blind/high", "coworker:blind/low"
    ]  # fmt: skip
    assert doc["config"]["population"] == "test"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--interaction", "extreme"], "--interaction must be a comma-separated list"),
        (["--shields", "ttc,laser"], "--shields must be a comma-separated list"),
        (["--humans", "robot"], "--humans: human must be one of"),
        (["--substeps", "0"], "--substeps must be an integer from 1 to 100, got 0"),
    ],
)
def test_contacts_eval_refuses_bad_names_in_one_line(tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as exc:
        contacts_eval.main(["--episodes", "1", "--out", str(tmp_path / "x"), *args])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_contacts_eval_runs_at_other_substeps(tmp_path, monkeypatch):
    doc = contacts_eval.main(
        ["--episodes", "1", "--workers", "1", "--max-episode-s", "3", "--out", str(tmp_path),
         "--shields", "ttc", "--substeps", "5"]
    )  # fmt: skip
    assert doc["config"]["substeps"] == 5
    assert "5 physics substeps per 10 ms tick" in (tmp_path / "contacts_eval.md").read_text()

    def units_of(substeps):
        seen = []
        monkeypatch.setattr(contacts_eval, "run_units", lambda us, *a, **k: seen.extend(us))
        with pytest.raises(AttributeError):  # the stub returns no report: the units are enough
            contacts_eval.run(1, shields=("ttc",), substeps=substeps)
        return seen

    (five,) = units_of(5)
    assert five.params == (("env.substeps", 5),)
    assert five.make_env().unwrapped.cell.sim_cfg.substeps == 5
    (default,) = units_of(contacts_eval.DEFAULT_SUBSTEPS)
    assert default.params == ()  # the very units of a run without --substeps


def _doc(substeps, rows):
    """A contacts_eval.json with one setting and one shield; rows: (seed, completion, stops,
    time moving, contacts while moving)."""
    return {
        "config": {"substeps": substeps},
        "episodes": {
            "coworker/high": {
                "ttc": [
                    {"seed": s, "completion_time_s": c, "n_stops": n, "time_moving_s": t,
                     "contacts_moving": k, "arm_contacts_moving": 0}
                    for s, c, n, t, k in rows
                ]
            }
        },
    }  # fmt: skip


def test_compare_sets_two_runs_side_by_side_paired_on_their_seeds():
    before = _doc(5, [(0, 50.0, 1, 40.0, 0), (1, 60.0, 2, 42.0, 0), (2, None, 3, 44.0, 0)])
    after = _doc(2, [(0, 52.0, 1, 40.0, 0), (1, None, 2, 42.0, 1), (2, 70.0, 1, 47.0, 0)])
    md = contacts_eval.compare(before, after)
    rows = {line.split(" | ")[2]: line for line in md.splitlines() if line.startswith("| ttc")}
    # completion: paired only on seed 0, where both filled the tray: +2.0
    assert "| 2.0 [2.0, 2.0] (n=1) |" in rows["completion time (s)"]
    assert "| 0 / 1 |" in rows["completion time (s)"]  # contacts while moving, before / after
    # stops: differences 0, 0, -2: mean -0.67 over 3 seeds, t interval with 2 dof
    assert "| -0.67 [-3.54, 2.20] (n=3) |" in rows["stops / episode"]
    assert "| 2.00 [-0.48, 4.48] | 1.33 [-0.10, 2.77] | yes |" in rows["stops / episode"]
    # time moving: 42.0 [37.0, 47.0] before, 43.0 after, each inside the other's interval
    assert "| yes |" in rows["time moving (s)"]
    assert "before: 5 substeps per tick, after: 2 substeps per tick" in md
    far = _doc(2, [(0, 50.0, 1, 90.0, 0), (1, 60.0, 2, 92.0, 0), (2, None, 3, 94.0, 0)])
    assert "| no |" in contacts_eval.compare(before, far).splitlines()[-1]


def test_compare_refuses_a_file_that_is_not_an_evaluation_in_one_line(tmp_path, capsys):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(_doc(5, [(0, 50.0, 1, 40.0, 0)])))
    (tmp_path / "bad.json").write_text('{"settings": {}}')
    (tmp_path / "broken.json").write_text("{")
    for other, match in (
        ("bad.json", "is not a contacts_eval.json"),
        ("broken.json", "cannot read"),
    ):
        with pytest.raises(SystemExit) as exc:
            contacts_eval.main(
                ["--compare", str(good), str(tmp_path / other), "--out", str(tmp_path / "x")]
            )
        assert exc.value.code == 2 and match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    contacts_eval.main(["--compare", str(good), str(good), "--out", str(tmp_path / "x")])
    assert "| 0.0 [0.0, 0.0] (n=1) |" in (tmp_path / "x" / "contacts_compare.md").read_text()


@pytest.mark.slow
def test_no_contact_while_moving_in_200_high_interaction_episodes(tmp_path):
    doc = contacts_eval.main(["--episodes", "200", "--out", str(tmp_path)])
    s = doc["settings"]["coworker/high"]
    for shield in ("ttc", "iso", "fuzzy_iso"):
        assert s[shield]["contacts_moving"] + s[shield]["arm_contacts_moving"] == 0, (
            shield,
            s[shield]["episodes_with_contact_moving"],
        )
    assert s["none"]["contacts_moving"] > 0  # the count can fail


def test_free_running_rollouts_report_a_rate_and_each_envs_time():
    rate, walls = perf_env.free_running_throughput(2, 3)
    assert rate > 0 and len(walls) == 2 and all(w > 0 for w in walls)
