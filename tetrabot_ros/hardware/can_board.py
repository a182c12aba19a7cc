"""
A simulated regulator board on a python-can bus, speaking the canframes layout.

It collects the four setpoint frames of an update, drives a RegulatorBank with
them (in fractions of full scale) and answers with four status frames. Its
watchdog vents every channel when no complete update arrives for
``watchdog_s``. ``silent = True`` makes it stop answering (a lost link).
"""

from collections import deque
import threading
import time

import numpy as np

from . import canframes as cf
from .canlink import import_can, open_bus
from .itv3050 import RegulatorBank


class SimulatedBoard:
    """Twelve simulated ITV3050s behind a CAN interface."""

    def __init__(self, interface='virtual', channel='tetrabot', setpoint_id=cf.SETPOINT_ID,
                 status_id=cf.STATUS_ID, tau_s=0.1, dead_time_s=0.02, watchdog_s=0.5):
        can = self._can = import_can()
        self._ids = (setpoint_id, status_id)
        self._bank = RegulatorBank(cf.PER_FRAME * cf.FRAMES, tau_s, dead_time_s,
                                   t0=time.monotonic())
        self._watchdog_s = watchdog_s
        self._lock = threading.Lock()
        self._partial = {}
        self._last_update = time.monotonic()
        self.flags = 0
        self.silent = False
        self.updates = deque(maxlen=10000)  # (counter, codes) of complete updates, in order
        self._bus = open_bus(can, interface, channel)
        self._notifier = can.Notifier(self._bus, [self._on_message], timeout=0.1)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _on_message(self, msg):
        index = msg.arbitration_id - self._ids[0]
        if msg.is_extended_id or not 0 <= index < cf.FRAMES or len(msg.data) != 8:
            return
        counter, frame_index, codes = cf.unpack(msg.data)
        if frame_index != index:
            return
        with self._lock:
            frames = self._partial.setdefault(counter, {})
            frames[index] = codes
            if len(frames) < cf.FRAMES:
                return
            self._partial.clear()  # an earlier incomplete update is obsolete now
            all_codes = [code for i in range(cf.FRAMES) for code in frames[i]]
            now = time.monotonic()
            self._bank.set_target(now, np.array(all_codes) / cf.FULL)
            self._last_update = now
            self.flags &= ~cf.WATCHDOG
            self.updates.append((counter, all_codes))
            monitor = cf.to_codes(self._bank.pressure(now))
            flags = self.flags
        if not self.silent:
            self._send_status(counter, flags, monitor)

    def _send_status(self, counter, flags, monitor):
        for i in range(cf.FRAMES):
            data = cf.pack(counter, flags, monitor[cf.PER_FRAME * i:cf.PER_FRAME * (i + 1)])
            self._bus.send(self._can.Message(arbitration_id=self._ids[1] + i,
                                             is_extended_id=False, data=data))

    def _watch(self):
        while not self._stop.wait(0.02):
            with self._lock:
                now = time.monotonic()
                if now - self._last_update > self._watchdog_s and not self.flags & cf.WATCHDOG:
                    self._bank.set_target(now, np.zeros(cf.PER_FRAME * cf.FRAMES))
                    self.flags |= cf.WATCHDOG

    def pressures(self):
        """Return the regulators' outputs now, in fractions of full scale."""
        with self._lock:
            return self._bank.pressure(time.monotonic())

    def close(self):
        """Stop the watchdog and leave the bus."""
        self._stop.set()
        self._thread.join()
        self._notifier.stop()
        self._bus.shutdown()
