"""One falsifying motion built from a report's values, and a part of a batch."""

import numpy as np
import pytest

from ttc_gym.humans.adversary import HandMotion, HandMotionSpace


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
