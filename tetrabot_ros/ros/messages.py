"""
Build and parse the 12-channel pressure messages (``pressure/command``, ``pressure/measured``).

std_msgs/Float64MultiArray, values in pascals, physical channel order
``3 * (limb - 1) + (muscle - 1)``, labelled with ``interfaces.PRESSURE_LAYOUT``: ``limb``
(size 4, stride 12) x ``muscle`` (size 3, stride 3), ``data_offset = 0``. Also the QoS
profiles that the command and latched topics of the graph share.
"""

import array
import struct

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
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
    One message of a fixed layout, kept serialized; its float64 array and stamp rewritten in place.

    ``msg`` is the message, built once with its names or layout; ``field`` its float64
    sequence field, of ``size`` values. The message is serialized once (CDR, the bytes rmw
    sends): :attr:`values` is a numpy view of the field's doubles inside those bytes and
    :meth:`set_stamp` writes ``header.stamp`` there. :meth:`publish` hands the bytes to
    rclpy's serialized publish, which converts nothing; publishing ``msg`` would build the
    C message from the Python one each time, every name string included.
    """

    def __init__(self, msg, field, size):
        """Serialize ``msg`` with ``size`` values in ``field``; find them and the stamp."""
        # distinct doubles and stamp fields mark where the values lie in the bytes
        marks = np.random.default_rng(14).uniform(1.0, 2.0, size)
        setattr(msg, field, array.array('d', marks))
        stamped = hasattr(msg, 'header')
        if stamped:
            msg.header.stamp.sec, msg.header.stamp.nanosec = _MARK_SEC, _MARK_NANOSEC
        self._bytes = bytearray(serialize_message(msg))
        order = '<' if self._bytes[1] & 1 else '>'   # the CDR encapsulation: LE or BE
        self._view = np.frombuffer(self._bytes, dtype=order + 'f8', count=size,
                                   offset=_unique(self._bytes, marks.astype(order + 'f8')
                                                  .tobytes(), field))
        self._view[:] = 0.0
        self._stamp = None
        if stamped:
            self._stamp = struct.Struct(order + 'iI')
            self._stamp_at = _unique(self._bytes, self._stamp.pack(_MARK_SEC, _MARK_NANOSEC),
                                     'header.stamp')
            self._stamp.pack_into(self._bytes, self._stamp_at, 0, 0)
            msg.header.stamp.sec, msg.header.stamp.nanosec = 0, 0
        setattr(msg, field, array.array('d', bytes(8 * size)))
        self.msg = msg   # the message as built (zeros, stamp 0): what the bytes hold at first

    @property
    def values(self):
        """Return the writable float64 array of the field: writing it writes the bytes."""
        return self._view

    def set_stamp(self, sec, nanosec):
        """Write ``header.stamp`` (the message must have a header)."""
        self._stamp.pack_into(self._bytes, self._stamp_at, sec, nanosec)

    def fill(self, values):
        """Copy ``values`` (exactly ``size`` numbers) in; return the serialized message."""
        self._view[:] = values
        return bytes(self._bytes)

    def publish(self, publisher):
        """Publish the message as it now is on ``publisher`` (of the message's type)."""
        publisher.publish(bytes(self._bytes))


_MARK_SEC, _MARK_NANOSEC = 0x5EC0_A7B1, 0x3B9A_C9F7   # a stamp no message template holds


def _unique(data, pattern, what):
    """Return the one offset of ``pattern`` in ``data``; RuntimeError if not exactly one."""
    at = data.find(pattern)
    if at < 0 or data.find(pattern, at + 1) >= 0:
        raise RuntimeError(f'cannot place {what} in the serialized message')
    return at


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
