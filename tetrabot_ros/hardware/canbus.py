"""
The can backend: setpoints to a regulator board over CAN with python-can.

Frame layout in :mod:`tetrabot_ros.hardware.canframes`, the bus opened by
:mod:`tetrabot_ros.hardware.canlink`. The link counts as lost when no status frame
has arrived for ``status_timeout_s``. ``simulate_board`` starts a
:class:`~tetrabot_ros.hardware.can_board.SimulatedBoard` on the same bus (for the
``virtual`` interface: demos and tests without hardware).
"""

import math
import threading
import time

import numpy as np

from . import canframes as cf
from .base import Backend, BackendError, BackendUnavailable, LinkLost, Option
from .can_board import SimulatedBoard
from .canlink import import_can, open_bus


class CanBackend(Backend):
    """Regulator setpoints as CAN frames to a regulator board, monitor values back."""

    name = 'can'
    options = {
        'interface': Option('socketcan', 'python-can interface (socketcan, virtual, ...)'),
        'channel': Option('can0', 'python-can channel'),
        'bitrate': Option(0, 'bit rate (0: as the interface is configured)', 'bit/s'),
        'setpoint_id': Option(cf.SETPOINT_ID, 'CAN ID of the first setpoint frame'),
        'status_id': Option(cf.STATUS_ID, 'CAN ID of the first status frame'),
        'status_timeout_s': Option(0.5, 'link lost after this long without a status frame', 's'),
        'simulate_board': Option(False, 'run a simulated regulator board on the same bus'),
    }

    def __init__(self, channel_map, interface='socketcan', channel='can0', bitrate=0,
                 setpoint_id=cf.SETPOINT_ID, status_id=cf.STATUS_ID, status_timeout_s=0.5,
                 simulate_board=False, clock=time.monotonic):
        super().__init__(channel_map)
        if channel_map.size > cf.PER_FRAME * cf.FRAMES:
            raise BackendUnavailable(f'the CAN board has {cf.PER_FRAME * cf.FRAMES} channels')
        if not 0 < status_timeout_s < math.inf:
            raise BackendUnavailable(
                f'can.status_timeout_s must be a time > 0 s, not {status_timeout_s}')
        can = self._can = import_can()
        self._ids = (setpoint_id, status_id)
        self._timeout = status_timeout_s
        self._clock = clock
        self._lock = threading.Lock()
        self._monitor = np.full(cf.PER_FRAME * cf.FRAMES, np.nan)
        self._flags = 0
        self._last_status = clock()
        self._counter = 0
        self._bus = open_bus(can, interface, channel, bitrate)
        self.board = None
        if simulate_board:
            try:
                self.board = SimulatedBoard(interface, channel, setpoint_id, status_id)
            except BackendUnavailable:
                self._bus.shutdown()
                raise
        self._notifier = can.Notifier(self._bus, [self._on_message], timeout=0.1)

    def _on_message(self, msg):
        index = msg.arbitration_id - self._ids[1]
        if msg.is_extended_id or not 0 <= index < cf.FRAMES or len(msg.data) != 8:
            return
        _, flags, codes = cf.unpack(msg.data)
        with self._lock:
            self._monitor[cf.PER_FRAME * index:cf.PER_FRAME * (index + 1)] = codes
            self._flags = flags
            self._last_status = self._clock()

    def write(self, pressures_pa):
        """Send one update: four setpoint frames with the next alive counter."""
        codes = np.zeros(cf.PER_FRAME * cf.FRAMES, dtype=int)
        codes[list(self.channel_map.backend_channel)] = cf.to_codes(
            self.channel_map.input_fraction(pressures_pa))
        self._counter = (self._counter + 1) & 0xFF
        for i in range(cf.FRAMES):
            msg = self._can.Message(
                arbitration_id=self._ids[0] + i, is_extended_id=False,
                data=cf.pack(self._counter, i, codes[cf.PER_FRAME * i:cf.PER_FRAME * (i + 1)]))
            try:
                self._bus.send(msg, timeout=0.05)
            except self._can.CanError as err:
                raise BackendError(f'CAN send failed: {err}') from None

    def read(self):
        """Return the monitor pressures of the last status frames (None before the first)."""
        with self._lock:
            age = self._clock() - self._last_status
            codes, flags = self._monitor.copy(), self._flags
        if age > self._timeout:
            raise LinkLost(f'no status frame from the regulator board for {age:.2f} s')
        if flags & cf.FAULT:
            raise BackendError('the regulator board reports a fault')
        if np.isnan(codes).any():
            return None  # not every status frame has arrived yet
        return self.channel_map.from_fraction(self.channel_map.from_backend(codes / cf.FULL))

    def close(self):
        """Stop listening and shut the bus (and the simulated board) down."""
        self._notifier.stop()
        self._bus.shutdown()
        if self.board is not None:
            self.board.close()
