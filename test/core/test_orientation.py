"""Remap helpers (tetrabot_ros.core.orientation)."""

import numpy as np

from tetrabot_ros.core.orientation import (next_orientation, orientation_keeping_front,
                                           up_in_gait_frame)
from tetrabot_ros.model.kinematics import limb_axes, orientation_for, orientations


def test_up_in_gait_frame_points_along_the_body_limb():
    axes = limb_axes()
    for o in orientations():
        up = up_in_gait_frame(o, axes[o.top_limb - 1])
        assert np.allclose(up, [0.0, 0.0, 1.0])
    assert up_in_gait_frame(orientations()[3], None) is None


def test_orientation_keeping_front():
    assert orientation_keeping_front(4, 2) == orientation_for(4, 2)
    assert orientation_keeping_front(2, 2) == orientation_for(2)   # front became top
    assert orientation_keeping_front(3) == orientation_for(3)


def test_next_orientation_walks_all_twelve_and_wraps():
    every = orientations()
    seen = [every[0]]
    for _ in range(len(every)):
        seen.append(next_orientation(seen[-1]))
    assert [o.index for o in seen] == list(range(len(every))) + [0]
