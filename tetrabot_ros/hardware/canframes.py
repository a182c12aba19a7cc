"""
The regulator board's CAN frame layout (classic CAN, 11-bit IDs, 8 data bytes).

Setpoints, driver to board, IDs ``setpoint_id + i`` for i = 0..3, one update =
all four frames, each ``<BBHHH`` little-endian:
byte 0 alive counter (the same in the four frames, +1 mod 256 per update),
byte 1 frame index i, bytes 2..7 the setpoints of backend channels 3i..3i+2 as
16-bit codes, 0..65535 over the regulator's input range (0..10 V on an ITV3050-3x).

Status, board to driver, IDs ``status_id + i``, sent as four frames once the
board has all four setpoint frames of an update, each ``<BBHHH``: byte 0 the
counter of that update, byte 1 flags (:data:`WATCHDOG`, :data:`FAULT`), bytes
2..7 the monitor readings of channels 3i..3i+2, 0..65535 over 0..full scale.
A board that receives no complete update for its watchdog time vents and sets
:data:`WATCHDOG` until updates resume.
"""

import struct

import numpy as np

SETPOINT_ID = 0x200
STATUS_ID = 0x280
PER_FRAME = 3
FRAMES = 4
FULL = 0xFFFF
WATCHDOG = 0x01
FAULT = 0x02
_FORMAT = struct.Struct('<BBHHH')


def to_codes(fractions):
    """Return 16-bit codes of ``fractions`` (0..1 of range), held inside 0..65535."""
    return np.round(np.clip(np.asarray(fractions, dtype=float), 0.0, 1.0) * FULL).astype(int)


def pack(counter, index, codes):
    """Return the 8 data bytes of frame ``index`` carrying three codes."""
    return _FORMAT.pack(counter & 0xFF, index, *(int(c) for c in codes))


def unpack(data):
    """Return (counter, index_or_flags, three codes) from 8 data bytes."""
    counter, second, *codes = _FORMAT.unpack(bytes(data))
    return counter, second, codes
