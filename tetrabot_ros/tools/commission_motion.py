"""
The motion pass of ``tetrabot commission``: does each step move the robot as it should.

During the pressure steps a motion sensor (the IMU's up direction in the hub frame) is
sampled with the pressures. A healthy twin, run in this process through the same
protocol and the same checks, gives the change each step should make;
:func:`~tetrabot_ros.hardware.commission.judge_motion` compares the two. This catches
swapped tubes, which pressure alone cannot see, and tells swapped outputs from swapped
monitors, within what the sensor can tell apart
(:func:`~tetrabot_ros.hardware.commission.blind_pairs`).
"""

import numpy as np

from .commission_run import run_protocol
from ..core.safety import Supervisor
from ..hardware.commission import blind_pairs, judge_motion, motion_responses
from ..model.params import load_params
from ..model.pressure import PA_PER_BAR


class TwinBackend:
    """A twin in this process as a backend: setpoints in, its monitors' readings out."""

    name = 'twin'

    def __init__(self, twin):
        self.twin = twin

    def write(self, pressures_pa):
        """Give the twin's regulators the setpoints [Pa]."""
        self.twin.command(np.asarray(pressures_pa) / PA_PER_BAR)

    def read(self):
        """Return the twin's monitor readings [Pa]."""
        return self.twin.measured() * PA_PER_BAR


def expected_motion(protocol, limits, params=None):
    """Return the motion responses (12, 3) of a healthy twin through ``protocol``."""
    from ..sim.twin import Twin

    twin = Twin(params or load_params())
    try:
        record = run_protocol(TwinBackend(twin), Supervisor(limits, twin.t), protocol,
                              clock=lambda: twin.t, sleep=twin.advance,
                              probe=twin.up_in_robot)
    finally:
        twin.close()
    return motion_responses(record.t, record.motion, protocol)


def motion_pass(record, protocol, limits, findings, params=None):
    """Return (the motion findings, the JSON of the pass) of a run sampled with a probe."""
    measured = motion_responses(record.t, record.motion, protocol)
    expected = expected_motion(protocol, limits, params)
    found = judge_motion(measured, expected, findings)
    return found, {'measured': np.round(measured, 5).tolist(),
                   'expected': np.round(expected, 5).tolist(),
                   'not_told_apart': [list(pair) for pair in blind_pairs(expected)]}
