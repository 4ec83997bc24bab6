"""TrayCollab-v0: the published checkers, determinism, the semi-MDP's outcomes, errors, metrics."""

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from ttc_gym.agents.scripted import RandomPlanner, run_episode

import ttc_gym  # noqa: F401
from ttc_gym.envs import TrayCollabEnv
from ttc_gym.humans import HumanModel, HumanStep

INFO_KEYS = {
    "sim_time_s",
    "time_moving_s",
    "time_stopped_s",
    "n_stops",
    "targets_filled_robot",
    "targets_filled_human",
    "min_separation_m",
    "episode_min_separation_m",
    "contacts_moving",
    "contacts_stopped",
    "cost",
    "episode_cost",
}


@pytest.mark.parametrize("shield", ["ttc", "iso", "fuzzy_iso", "none", "ttc_scaled"])
def test_gymnasium_and_sb3_checkers_pass(shield):
    env = gym.make("TrayCollab-v0", shield=shield, max_episode_s=15.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker's warning fails the test
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_model_and_data_are_mujoco_objects_and_obs_names_fit():
    env = gym.make("TrayCollab-v0")
    u = env.unwrapped
    assert isinstance(u.model, mujoco.MjModel) and isinstance(u.data, mujoco.MjData)
    obs, info = env.reset(seed=0)
    assert obs.shape == (24 + 5 * 12,) == (len(u.obs_names),)
    assert env.action_space == gym.spaces.Discrete(13)
    tcp = u.data.site_xpos[u.model.site("tcp").id]
    L = u.obs_layout
    np.testing.assert_allclose(obs[L.tcp], tcp, atol=1e-5)  # starts at the safe pose
    np.testing.assert_allclose(obs[L.tcp], (0.32, -0.22, 0.22), atol=2e-3)
    assert u.obs_names[14] == "filled_0" and u.obs_names[65] == "time_left"
    assert u.obs_names[-1] == "partner_closing_11" and L.base_size == 18 + 4 * 12
    # the layout is the one source of indices: its blocks tile the observation, in order
    assert (L.hand, L.human_target, L.stopped, L.time_left) == (slice(8, 11), slice(50, 62), 62, 65)
    assert (L.partner_speed, L.partner_tcp_closing, L.partner_closing) == (66, 71, slice(72, 84))
    assert u.obs_names[L.filled][0] == "filled_0" and u.obs_names[L.margin] == "margin"
    # medium: the robot may fill its own and the shared compartments (all free), and wait
    np.testing.assert_array_equal(info["action_mask"], np.append(u.owner != 1, True))
    assert (u.owner == 1).sum() == 3 and (u.owner == 0).sum() == 3


def rollout(seed, **kwargs):
    env = gym.make("TrayCollab-v0", **kwargs)
    obs, info = env.reset(seed=seed)
    planner = RandomPlanner(seed)
    out = [obs]
    for _ in range(6):
        obs, r, term, trunc, info = env.step(planner.act(obs, env.unwrapped.action_masks()))
        out.append((obs, r, {k: v for k, v in info.items() if k != "action_mask"}))
        if term or trunc:
            break
    return out


def test_same_seed_same_observations_rewards_and_infos():
    kw = {"interaction": "high", "sensor_noise_std_m": 0.01, "sensor_latency_s": 0.05}
    a, b, c = rollout(5, **kw), rollout(5, **kw), rollout(6, **kw)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1] == y[1] and x[2] == y[2]
    assert any(not np.array_equal(x[0], y[0]) for x, y in zip(a[1:], c[1:], strict=False))


def test_a_random_planner_completes_an_episode():
    env = gym.make("TrayCollab-v0", interaction="low")
    info = run_episode(env, RandomPlanner(0), seed=0)
    assert info["terminated"] and not info["truncated"]
    assert info["targets_filled_robot"] + info["targets_filled_human"] == 12
    assert info["targets_filled_robot"] == 6  # low interaction: the robot owns half the tray
    assert info["completion_time_s"] > 20.0
    assert info["contacts_moving"] == 0
    assert set(INFO_KEYS) <= set(info)
    # the robot's tokens really are in their compartments (the last one given time to drop)
    u = env.unwrapped
    for _ in range(50):
        u.cell.tick(u.layout.rest, np.zeros(3))
    placed = [u.cell.token_position(t) for t in u._robot_tokens[: u.plan.next_token]]
    for p in placed:
        d = np.linalg.norm(u.compartments[:, :2] - p[:2], axis=1)
        assert d.min() < u.cell_cfg.pitch_m / 2 and p[2] < 0.03


def test_rewards_are_the_sum_of_their_terms_and_cost_counts_moving_contacts():
    env = gym.make("TrayCollab-v0", shield="none", interaction="high")
    obs, info = env.reset(seed=1)
    planner, total_cost = RandomPlanner(1), 0.0
    for _ in range(40):
        obs, r, term, trunc, info = env.step(planner.act(obs, env.unwrapped.action_masks()))
        assert r == pytest.approx(sum(info["reward_terms"].values()))
        total_cost += info["cost"]
        # the cost counts the person's contacts while moving: the hand's and the arm's
        person = info["contacts_moving"] + info["arm_contacts_moving"]
        assert info["episode_cost"] == total_cost == person
        if term or trunc:
            break


def test_the_human_wait_term_pays_each_second_the_person_waited_for_the_robot():
    """With ``human_wait_per_s`` set, the step's term is the weight times the step's
    ``human_wait_s``, and the episode's waits add up to the fluency metric; by default the
    term is 0 and the reward is the other terms' sum as before."""
    weights = {"human_wait_per_s": -0.3}
    env = gym.make("TrayCollab-v0", interaction="high", reward_weights=weights)
    plain = gym.make("TrayCollab-v0", interaction="high")
    obs, _ = env.reset(seed=2)
    plain.reset(seed=2)
    planner, waited = RandomPlanner(2), 0.0
    for _ in range(30):
        a = planner.act(obs, env.unwrapped.action_masks())
        obs, r, term, trunc, info = env.step(a)
        _, r0, *_, info0 = plain.step(a)
        wait = info["step_fluency"]["human_wait_s"]
        assert info["reward_terms"]["human_wait"] == -0.3 * wait
        assert info0["reward_terms"]["human_wait"] == 0.0
        assert r == pytest.approx(r0 - 0.3 * wait)
        waited += wait
        if term or trunc:
            break
    assert waited > 1.0 and waited == pytest.approx(info["human_wait_s"])


class Thief(HumanModel):
    """Fills whatever compartment the robot heads for, at once; stays far away."""

    fills_compartments = True

    def _reset(self):
        return np.array([1.0, 0.5, 0.3])

    def step(self, world):
        k = (
            world.robot_target
            if world.robot_target >= 0 and not world.occupancy[world.robot_target]
            else -1
        )
        return HumanStep(np.array([1.0, 0.5, 0.3]), np.zeros(3), k, False, k)


def test_a_target_taken_by_the_human_abandons_the_move():
    env = TrayCollabEnv(human=Thief(), interaction="high")
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(3)
    assert info["outcome"] == "taken" and env.occupancy[3]
    assert info["targets_filled_human"] == 1 and info["targets_filled_robot"] == 0
    assert info["sim_time_s"] < 0.05  # abandoned at the first tick
    assert not env.action_masks()[3]


def test_a_stop_is_resolved_by_the_human_resume():
    env = gym.make("TrayCollab-v0", human="scripted:A", human_params={"reaction_time_s": 0.5})
    env.reset(seed=0)
    outcomes, stops_before = [], 0
    for _ in range(4):
        _, _, _, _, info = env.step(0)
        outcomes.append(info["outcome"])
        if info["outcome"] == "resumed":
            break
        stops_before = info["n_stops"]
    assert "resumed" in outcomes
    assert info["n_stops"] > stops_before and info["time_stopped_s"] >= 0.5
    assert info["reward_terms"]["safety_stop"] == -1.0 * (info["n_stops"] - stops_before)


def test_masked_action_is_a_flagged_penalised_wait_and_out_of_space_is_an_error():
    env = gym.make("TrayCollab-v0", interaction="low")
    u = env.unwrapped
    env.reset(seed=0)
    human_owned = int(np.flatnonzero(u.owner == 1)[0])
    _, r, _, _, info = env.step(human_owned)
    assert info["masked_action"] and info["action_executed"] == u.wait_action
    assert info["outcome"] == "waited" and info["sim_time_s"] == pytest.approx(1.0, abs=0.011)
    assert info["reward_terms"]["masked_action"] == -0.1
    with pytest.raises(ValueError, match="action"):
        env.step(13)
    with pytest.raises(ValueError, match="action"):
        env.step(-1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shield": "laser"}, "shield"),
        ({"shield": "ttc", "shield_params": {"ttstop": 1}}, "shield_params"),
        ({"interaction": "extreme"}, "interaction"),
        ({"tray_rows": 0}, "tray_rows"),
        ({"tray_cols": 2.5}, "tray_cols"),
        ({"sphere_set": "skeleton"}, "sphere_set"),
        ({"human": "robot"}, "human"),
        ({"human": "scripted:Z"}, "case"),
        ({"human_params": {"peak_speed_range_mps": (0.6, 0.3)}}, "peak_speed_range_mps"),
        ({"reward_weights": {"bonus": 1.0}}, "reward_weights"),
        ({"sensor_noise_std_m": -0.1}, "sensor_noise_std_m"),
        ({"nominal_speed_mps": 0.0}, "nominal_speed_mps"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"max_episode_s": -5}, "max_episode_s"),
    ],
)
def test_bad_kwargs_name_themselves(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("TrayCollab-v0", **kwargs)


def test_whole_body_sphere_set_and_a_small_tray():
    env = gym.make("TrayCollab-v0", sphere_set="whole_body", tray_rows=2, tray_cols=2)
    obs, info = env.reset(seed=0)
    assert obs.shape == (24 + 5 * 4,) and env.action_space.n == 5
    obs, r, term, trunc, info = env.step(int(np.flatnonzero(info["action_mask"][:-1])[0]))
    assert info["outcome"] in ("placed", "taken", "resumed")


def test_rgb_array_render_shows_the_cell():
    env = gym.make("TrayCollab-v0", render_mode="rgb_array", width=96, height=72)
    env.reset(seed=0)
    image = env.render()
    env.close()
    assert image.shape == (72, 96, 3) and image.std() > 10


def test_async_vector_env():
    envs = gym.make_vec("TrayCollab-v0", num_envs=2, vectorization_mode="async", max_episode_s=10.0)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (2, 84) and info["action_mask"].shape == (2, 13)
    obs, r, term, trunc, info = envs.step(np.array([12, 12]))  # both wait
    np.testing.assert_allclose(info["sim_time_s"], 1.0, atol=0.011)
    envs.close()


@pytest.mark.parametrize(
    "kw",
    [
        {"shield": "ttc"},
        {"shield": "iso", "sphere_set": "whole_body"},
        {"shield": "fuzzy_iso", "sensor_noise_std_m": 0.01, "sensor_latency_s": 0.05},
    ],
)
def test_a_deep_copy_continues_bit_for_bit(kw):
    """``copy.deepcopy(env)`` mid-episode (for planning by rollouts): the copy and the original
    give the same observations, rewards and infos for the same actions. The controller's
    Jacobian halves are views of one array, which a plain copy would split (then the copy's arm
    drifted by 1e-5 within a step)."""
    import copy

    env = gym.make("TrayCollab-v0", interaction="high", **kw)
    obs, _ = env.reset(seed=3)
    planner = RandomPlanner(3)
    for _ in range(2):
        obs, *_ = env.step(planner.act(obs, env.unwrapped.action_masks()))
    twin = copy.deepcopy(env)
    assert twin.unwrapped.data is not env.unwrapped.data
    c = twin.unwrapped.cell.controller
    assert np.shares_memory(c._jacp, c._jac_full) and np.shares_memory(c._jacr, c._jac_full)
    sensing, data = twin.unwrapped.cell.sensing, twin.unwrapped.data
    for view in sensing._kinematics:  # every sensing's views of the data
        assert any(np.shares_memory(view, a) for a in (data.site_xpos, data.cvel, data.subtree_com))
    for view in getattr(sensing, "_set_views", ()):
        assert np.shares_memory(view, sensing._sets)
    steps = 0
    for _ in range(4):
        a = planner.act(obs, env.unwrapped.action_masks())
        obs, r, term, trunc, info = env.step(a)
        obs2, r2, term2, trunc2, info2 = twin.step(a)
        np.testing.assert_array_equal(obs, obs2)
        assert (r, term, trunc) == (r2, term2, trunc2)
        assert {k: v for k, v in info.items() if k != "action_mask"} == {
            k: v for k, v in info2.items() if k != "action_mask"
        }
        steps += 1
        if term or trunc:
            break
    assert steps >= 2 and env.unwrapped.data.time > 3.0


@pytest.mark.parametrize("sim", [dict(), dict(sleep=False), dict(substeps=5)])
def test_the_ready_pose_settles_on_the_python_tick_where_the_compiled_tick_would_stop(sim):
    """The env settles its ready pose on the cell's Python tick (so that a process need not
    compile a tick for the "none" shield it settles with): the very joint angles and state
    the compiled tick reaches."""
    from ttc_gym.envs.tray_collab import READY, _ready_pose
    from ttc_gym.sim.cell import Cell, SimConfig

    cfg = SimConfig(**sim)
    compiled = Cell("none", sim=cfg)
    if not compiled.compiled:
        pytest.skip("the compiled tick is off (TTC_GYM_COMPILED_TICK=0)")
    q = compiled.settle_at(READY)
    assert _ready_pose(compiled.cell_cfg, cfg).tobytes() == q.tobytes()
