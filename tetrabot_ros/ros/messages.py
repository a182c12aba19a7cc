"""
Build and parse the 12-channel pressure messages (``pressure/command``, ``pressure/measured``).

std_msgs/Float64MultiArray, values in pascals, physical channel order
``3 * (limb - 1) + (muscle - 1)``, labelled with ``interfaces.PRESSURE_LAYOUT``: ``limb``
(size 4, stride 12) x ``muscle`` (size 3, stride 3), ``data_offset = 0``. Also the QoS
profiles that the command and latched topics of the graph share.
"""

import array

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, MultiArrayLayout

from ..interfaces import PRESSURE_LAYOUT
from ..model.topology import CHANNELS

#: Reliable, keep last 10: command and output topics (pressure/command, gait/command, ...).
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: Reliable, transient local, depth 1: latched topics (``orientation``).
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def pressure_layout():
    """Return the layout every pressure message carries."""
    return MultiArrayLayout(
        dim=[MultiArrayDimension(label=label, size=size, stride=stride)
             for label, size, stride in PRESSURE_LAYOUT],
        data_offset=0)


def pressure_msg(values_pa, stamp=None):
    """
    Return a Float64MultiArray of ``values_pa`` (12 pressures in Pa, physical order).

    Float64MultiArray has no header, so ``stamp`` (a time or None) does not
    travel: it is accepted so callers can treat all their outputs alike, and
    receivers judge a command's age by its receive time.
    """
    return Float64MultiArray(layout=pressure_layout(), data=[float(v) for v in values_pa])


class Preallocated:
    """
    One message of a fixed float64 array field, refilled in place for each publication.

    ``msg`` is the message (built once, e.g. with its names or layout); ``field`` its
    float64 sequence field, given ``size`` zeros once. :meth:`fill` copies the values
    into that storage through a numpy view, so a publication allocates nothing and
    skips rosidl's per-element check of a list; the values are the same doubles.
    """

    def __init__(self, msg, field, size):
        """Give ``msg.field`` ``size`` zeros and keep a writable view of them."""
        setattr(msg, field, array.array('d', bytes(8 * size)))
        self.msg = msg   # the setter may have copied: view what the message holds
        self._view = np.frombuffer(getattr(msg, field), dtype=np.float64)

    @property
    def values(self):
        """Return the writable float64 array of the field: writing it writes the message."""
        return self._view

    def fill(self, values):
        """Copy ``values`` (exactly ``size`` numbers) in; return the message."""
        self._view[:] = values
        return self.msg


def pressure_buffer():
    """Return a :class:`Preallocated` pressure message (the layout set once)."""
    return Preallocated(Float64MultiArray(layout=pressure_layout()), 'data',
                        CHANNELS)


def pressures_from_msg(msg):
    """
    Return the pressures of ``msg`` as a list of floats, in physical order.

    A message without a layout is taken as plain data; a layout other than
    4 limbs x 3 muscles, or a non-zero data_offset, raises ValueError. The
    number and the values of the data are for the caller to judge.
    """
    layout = msg.layout
    if layout.data_offset != 0:
        raise ValueError(f'layout data_offset is {layout.data_offset}, expected 0')
    if layout.dim:
        shape = tuple((d.label, d.size, d.stride) for d in layout.dim)
        if shape != PRESSURE_LAYOUT:
            raise ValueError(f'layout {shape} is not limb(4, stride 12) x muscle(3, stride 3)')
    return list(msg.data)
