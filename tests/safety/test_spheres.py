"""Sphere sets: minimum TTC and distance over all pairs against a plain double loop."""

import math

import numpy as np
import pytest

from ttc_gym.safety import SphereSet, min_distance, min_time_to_contact, time_to_contact


def test_min_over_pairs_matches_double_loop():
    rng = np.random.default_rng(11)
    for _ in range(20):
        robot = SphereSet(
            rng.uniform(-1, 1, (5, 3)), rng.normal(0, 0.5, (5, 3)), rng.uniform(0.02, 0.1, 5)
        )
        human = SphereSet(
            rng.uniform(-1, 1, (4, 3)), rng.normal(0, 0.5, (4, 3)), rng.uniform(0.02, 0.1, 4)
        )
        ttc = {
            (i, j): time_to_contact(
                robot.positions[i],
                robot.velocities[i],
                human.positions[j],
                human.velocities[j],
                robot.radii[i],
                human.radii[j],
            )
            for i in range(5)
            for j in range(4)
        }
        dist = {
            (i, j): np.linalg.norm(robot.positions[i] - human.positions[j])
            - robot.radii[i]
            - human.radii[j]
            for i in range(5)
            for j in range(4)
        }
        t = min_time_to_contact(robot, human)
        assert t.value == min(ttc.values()) and ttc[t.robot_index, t.human_index] == t.value
        d = min_distance(robot, human)
        assert d.value == pytest.approx(min(dist.values()))
        assert dist[d.robot_index, d.human_index] == pytest.approx(d.value)


def test_batched_sets():
    rng = np.random.default_rng(5)
    robot = SphereSet(rng.uniform(-1, 1, (7, 3, 3)), rng.normal(size=(7, 3, 3)), 0.05)
    human = SphereSet(rng.uniform(-1, 1, (7, 2, 3)), rng.normal(size=(7, 2, 3)), 0.05)
    t = min_time_to_contact(robot, human)
    assert t.value.shape == (7,)
    for b in range(7):
        one = min_time_to_contact(
            SphereSet(robot.positions[b], robot.velocities[b], 0.05),
            SphereSet(human.positions[b], human.velocities[b], 0.05),
        )
        assert one.value == t.value[b]


def test_nan_is_never_hidden():
    robot = SphereSet.single((0, 0, 0), (0, 0, 0), 0.05, name="tcp")
    human = SphereSet(
        np.array([[0.2, 0, 0], [np.nan, 0, 0]]), np.array([[-1.0, 0, 0], [0, 0, 0]]), 0.05
    )
    t = min_time_to_contact(robot, human)
    assert math.isnan(t.value) and t.human_index == 1
    assert robot.names == ("tcp",) and len(robot) == 1


def test_validation():
    with pytest.raises(ValueError, match=r"positions must have shape \(\.\.\., n, 3\)"):
        SphereSet(np.zeros(3), np.zeros(3), 0.05)
    with pytest.raises(ValueError, match="radii must be finite and > 0"):
        SphereSet(np.zeros((2, 3)), np.zeros((2, 3)), [0.05, -0.05])
    with pytest.raises(ValueError, match="names has 1 entries for 2 spheres"):
        SphereSet(np.zeros((2, 3)), np.zeros((2, 3)), 0.05, names=("a",))
    with pytest.raises(ValueError, match="velocities of shape"):
        SphereSet(np.zeros((2, 3)), np.zeros((3, 3)), 0.05)


def test_moved_keeps_the_spheres_and_checks_the_shapes():
    s = SphereSet(np.zeros((2, 3)), np.ones((2, 3)), [0.05, 0.06], ("a", "b"))
    m = s.moved(np.full((2, 3), 0.5), np.zeros((2, 3)))
    assert m.radii is s.radii and m.names == ("a", "b") and len(m) == 2
    np.testing.assert_array_equal(m.positions, 0.5)
    np.testing.assert_array_equal(s.positions, 0.0)  # the original is untouched
    with pytest.raises(ValueError, match=r"positions of shape \(2, 3\).*got \(3, 3\)"):
        s.moved(np.zeros((3, 3)), np.zeros((2, 3)))
