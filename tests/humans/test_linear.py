"""The chapter's simulated hand: a line at a speed, with velocity noise, integrated by Euler."""

import numpy as np
import pytest

from ttc_gym.humans import linear_hand


def test_noiseless_hand_moves_on_the_line_at_the_speed():
    traj = linear_hand([0.5, 0, 0.1], [-0.3, 0, 0], 101, 0.01)
    np.testing.assert_allclose(traj.positions[-1], [0.5 - 0.3 * 1.0, 0, 0.1])
    np.testing.assert_allclose(traj.velocities, np.tile([-0.3, 0, 0], (101, 1)))


def test_positions_integrate_the_reported_noisy_velocities():
    traj = linear_hand([0, 0, 0], [0.1, 0, 0], 500, 0.01, 0.1, np.random.default_rng(4))
    np.testing.assert_allclose(np.diff(traj.positions, axis=0), traj.velocities[:-1] * 0.01)
    noise = traj.velocities - [0.1, 0, 0]
    assert noise.std() == pytest.approx(0.1, rel=0.1)  # -20 dBW per axis


def test_same_seed_same_path():
    a = linear_hand([0, 0, 0], [0, 0.2, 0], 50, 0.01, 0.1, np.random.default_rng(7))
    b = linear_hand([0, 0, 0], [0, 0.2, 0], 50, 0.01, 0.1, np.random.default_rng(7))
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_ticks": 0}, "n_ticks"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"noise_std_mps": 0.1}, "rng"),
        ({"start_m": [0, np.nan, 0]}, "finite"),
        ({"velocity_mps": [0, 0]}, "velocity_mps"),
    ],
)
def test_bad_arguments_are_named(kwargs, match):
    args = {"start_m": [0, 0, 0], "velocity_mps": [0.1, 0, 0], "n_ticks": 10, "dt_s": 0.01} | kwargs
    with pytest.raises(ValueError, match=match):
        linear_hand(**args)
