"""The stochastic co-worker: minimum-jerk reaches at the drawn peak speed, the rules, seeds."""

import numpy as np
import pytest

from ttc_gym.envs.task import owners
from ttc_gym.humans import CoWorker, CoWorkerConfig, ResumePolicy, TaskLayout, WorldView, min_jerk
from ttc_gym.sim.scene import CellConfig

DT = 0.01


def layout(interaction="medium"):
    cfg = CellConfig()
    return TaskLayout(
        cfg.compartment_centers(),
        owners(3, 4, interaction),
        np.array([0.72, 0.38, 0.0]),
        np.array([0.85, 0.22, 0.12]),
    )


def world(t, occupancy, robot_target=-1, stopped=False, separation=1.0):
    return WorldView(
        t,
        np.array([0.3, -0.2, 0.2]),
        stopped,
        separation,
        occupancy,
        robot_target,
        0,
        np.zeros(3),
        0.0,
    )


def test_min_jerk_profile_hand_values():
    p0, p1 = np.zeros(3), np.array([0.3, 0.0, 0.0])
    np.testing.assert_allclose(min_jerk(p0, p1, 0.0)[0], p0)
    np.testing.assert_allclose(min_jerk(p0, p1, 1.0)[0], p1)
    mid, rate = min_jerk(p0, p1, 0.5)
    np.testing.assert_allclose(mid, [0.15, 0, 0])
    assert rate == pytest.approx(1.875)  # the peak of 30 t^2 (1 - t)^2
    assert min_jerk(p0, p1, 0.0)[1] == 0.0 == min_jerk(p0, p1, 1.0)[1]


def run(human, lay, seconds, occupancy=None, robot_target=-1):
    occupancy = np.zeros(lay.n, dtype=bool) if occupancy is None else occupancy
    steps = []
    for k in range(round(seconds / DT)):
        s = human.step(world(k * DT, occupancy, robot_target))
        if s.filled >= 0:
            assert not occupancy[s.filled]
            occupancy[s.filled] = True
        steps.append(s)
    return steps, occupancy


def test_reaches_peak_at_the_drawn_speed_and_fill_only_its_own_or_shared_compartments():
    lay = layout("medium")
    human = CoWorker(CoWorkerConfig(peak_speed_range_mps=(0.4, 0.4), noise_std_mps=0.0))
    human.reset(np.random.default_rng(0), lay, DT)
    steps, occupancy = run(human, lay, 60.0)
    speeds = np.linalg.norm([s.velocity for s in steps], axis=1)
    assert speeds.max() == pytest.approx(0.4, abs=0.01)
    filled = [s.filled for s in steps if s.filled >= 0]
    assert len(filled) == 9  # all the human's and shared compartments, one token each
    assert all(lay.owner[k] != 0 for k in filled)
    assert not occupancy[lay.owner == 0].any()
    # the hand visits the feeder before each placement
    pos = np.array([s.position for s in steps])
    assert np.linalg.norm(pos[:, :2] - lay.feeder[:2], axis=1).min() < 1e-6


def test_the_velocity_is_the_derivative_of_the_position_without_noise():
    lay = layout()
    human = CoWorker(CoWorkerConfig(noise_std_mps=0.0))
    human.reset(np.random.default_rng(1), lay, DT)
    steps, _ = run(human, lay, 10.0)
    pos = np.array([s.position for s in steps])
    vel = np.array([s.velocity for s in steps])
    np.testing.assert_allclose(np.diff(pos, axis=0) / DT, 0.5 * (vel[1:] + vel[:-1]), atol=0.02)


def test_noise_is_the_chapters_and_the_hand_stays_near_its_path():
    lay = layout()
    noisy = CoWorker(CoWorkerConfig(noise_std_mps=0.1))
    noisy.reset(np.random.default_rng(2), lay, DT)
    steps, _ = run(noisy, lay, 5.0)
    offsets = []
    for _ in range(500):
        noisy.step(world(0.0, np.zeros(lay.n, dtype=bool)))
        offsets.append(np.linalg.norm(noisy.offset))
    assert max(offsets) < 0.03  # the leak keeps the wobble within a few cm of the path
    v = np.array([s.velocity for s in steps])
    noise = np.diff(v, axis=0)  # the smooth part changes little between ticks
    assert np.std(noise) == pytest.approx(0.1 * np.sqrt(2), rel=0.15)


def test_same_seed_same_hand():
    lay = layout("high")
    paths = []
    for _ in range(2):
        h = CoWorker()
        h.reset(np.random.default_rng(9), lay, DT)
        steps, _ = run(h, lay, 8.0)
        paths.append(np.array([s.position for s in steps]))
    np.testing.assert_array_equal(paths[0], paths[1])


def test_at_high_interaction_it_goes_for_the_robots_target():
    lay = layout("high")
    human = CoWorker(CoWorkerConfig(steal_probability=1.0, noise_std_mps=0.0))
    human.reset(np.random.default_rng(0), lay, DT)
    steps, occupancy = run(human, lay, 8.0, robot_target=5)
    assert steps[-1].target in (5, -1)
    assert occupancy[5]  # it filled the robot's target


def test_resume_after_withdrawing_and_the_reaction_time():
    lay = layout()
    human = CoWorker(resume=ResumePolicy(withdraw_m=0.2, reaction_time_s=0.5))
    human.reset(np.random.default_rng(0), lay, DT)
    occ = np.zeros(lay.n, dtype=bool)
    presses = []
    for k in range(200):
        near = k < 50  # the hand is close to the robot for the first 0.5 s
        s = human.step(world(k * DT, occ, stopped=True, separation=0.05 if near else 0.5))
        presses.append(s.resume)
    first = presses.index(True)
    assert first == 50 + 50  # withdrawn at tick 50, then 0.5 s
    assert presses[first + 50]  # a refused command is repeated after another reaction time
    assert sum(presses) == 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"peak_speed_range_mps": (0.0, 0.5)}, "peak_speed_range_mps"),
        ({"pause_range_s": (2.0, 1.0)}, "pause_range_s"),
        ({"steal_probability": 1.5}, "steal_probability"),
        ({"noise_std_mps": -1.0}, "noise_std_mps"),
    ],
)
def test_bad_config_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CoWorkerConfig(**kwargs)
