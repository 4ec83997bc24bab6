"""One falsifying motion built from a report's values, and a part of a batch."""

import numpy as np
import pytest

from ttc_gym.humans.adversary import HandDynamics, HandMotion, HandMotionSpace


def test_one_motion_from_its_values_and_a_named_error_for_a_missing_one():
    space = HandMotionSpace()
    batch = space.decode(np.random.default_rng(1).uniform(size=(3, space.dim)))
    one = HandMotion.one(batch.at(2))
    for name in HandMotionSpace.names:
        assert getattr(one, name).tolist() == [getattr(batch, name)[2]]
    assert batch.take(np.array([False, False, True])).at(0) == batch.at(2)
    values = batch.at(0)
    del values["switch_s"]
    with pytest.raises(ValueError, match=r"needs \['switch_s'\]"):
        HandMotion.one(values)


def test_the_hand_slides_on_the_table_and_never_passes_it():
    # one hand diving at 45 degrees onto a table 0.05 m below it, one starting under it
    values = dict.fromkeys(HandMotionSpace.names, 0.0) | {"accel_mps2": 2.0, "switch_s": 3.0}
    motions = HandMotion.one(values).take(np.array([0, 0]))
    p0 = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, -0.2]])
    v0 = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    hand = HandDynamics(motions, p0, v0, floor_z_m=-0.05)
    assert hand.p[1, 2] == -0.05 and hand.p[0, 2] == 0.0  # lifted onto the table
    for k in range(100):
        p, v = hand.step(k * 0.01, np.zeros((2, 3)), 0.01)
        assert (p[:, 2] >= -0.05).all()
    # 5 ticks to reach the table, then along it at the hand's 1 m/s in x
    np.testing.assert_allclose(p[0], [1.0, 0.0, -0.05], atol=1e-12)
    np.testing.assert_allclose(p[1], [0.5, 1.0, -0.05], atol=1e-12)
    with pytest.raises(ValueError, match="floor_z_m"):
        HandDynamics(motions, p0, v0, floor_z_m=float("nan"))


@pytest.mark.parametrize("gap_bound", [0.02, 0.5])
def test_with_a_table_every_start_is_above_it_and_encode_inverts_decode(gap_bound):
    space = HandMotionSpace(gap_bound, floor_z_m=-0.05, radius_sum_m=0.1)
    x = np.random.default_rng(3).uniform(size=(2000, space.dim))
    m = space.decode(x)
    p, _ = HandMotionSpace.hand_start(m, np.zeros((2000, 3)), 0.1)
    assert p[:, 2].min() >= -0.05 - 1e-12
    assert p[:, 2].min() < -0.049  # the lowest elevation reaches the table
    assert m.start_elevation_rad.max() <= np.pi / 3 + 1e-12
    for i in (0, 7, 1999):
        np.testing.assert_allclose(space.encode(m.at(i)), x[i], atol=1e-12)
    # at the largest gap too, the lowest start lies on the table
    far = space.decode(np.array([[1.0, 0.5, 0.0, *[0.5] * 8]]))
    assert far.start_elevation_rad[0] == pytest.approx(np.arcsin(-0.05 / 1.1))
    with pytest.raises(ValueError, match="floor_z_m must be < 0"):
        HandMotionSpace(floor_z_m=0.01)
