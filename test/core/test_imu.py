"""The top limb from the IMU, with filtering and hysteresis (tetrabot_ros.core.imu)."""

import math

import numpy as np
import pytest

from tetrabot_ros.core.commands import MalformedInput
from tetrabot_ros.core.imu import UpTracker
from tetrabot_ros.model.kinematics import limb_axes


G = 9.81


def feed(tracker, ups, t0, rate=100.0, current=1):
    """Feed samples; return the list of (t, limb) switches, following them as the node does."""
    switches = []
    for i, up in enumerate(ups):
        t = t0 + i / rate
        tracker.update(G * np.asarray(up), t)
        top = tracker.switch_to(current, t)
        if top is not None:
            switches.append((t, top))
            current = top
    return switches, current


def test_a_lasting_topple_remaps_after_the_hold_time():
    axes = limb_axes()
    tr = UpTracker(hysteresis=0.3, hold=0.5, filter_time=0.1)
    switches, current = feed(tr, [axes[0]] * 50, 0.0)
    assert switches == [] and current == 1
    switches, current = feed(tr, [axes[2]] * 150, 0.5)
    assert [limb for _, limb in switches] == [3]
    assert switches[0][0] >= 0.5 + 0.5                   # held at least `hold`
    assert switches[0][0] < 0.5 + 1.0


def test_a_shaking_robot_does_not_flap():
    """Noisy samples around the edge between limbs 3 and 4 never remap back and forth."""
    axes = limb_axes()
    rng = np.random.default_rng(3)
    edge = axes[2] + axes[3]
    edge /= np.linalg.norm(edge)
    ups = [edge + 0.15 * (axes[2] - axes[3]) * math.sin(i * 0.9) + 0.2 * rng.normal(size=3)
           for i in range(400)]
    tr = UpTracker(hysteresis=0.3, hold=0.3, filter_time=0.2)
    switches, _ = feed(tr, ups, 0.0, current=3)
    assert switches == []
    # a brief jolt toward another limb is not enough either
    switches, _ = feed(tr, [axes[0]] * 20 + [axes[2]] * 100, 4.0, current=3)
    assert switches == []


def test_unusable_imu_sample_is_refused():
    tr = UpTracker()
    for bad in ([0.0, 0.0, 0.0], [float('nan'), 0.0, 9.8], [1.0, 2.0], [math.inf, 0.0, 9.8],
                [1e308, 1e308, 0.0]):
        with pytest.raises(MalformedInput):
            tr.update(bad, 0.0)
    assert tr.up is None and tr.fresh_up(0.0, 1.0) is None
    tr.update([0.0, 0.0, 9.8], 1.0)
    assert np.allclose(tr.fresh_up(1.2, 0.5), [0.0, 0.0, 1.0])
    assert tr.fresh_up(1.6, 0.5) is None                 # stale
