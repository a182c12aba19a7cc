"""
The commissioning run: the protocol's setpoints through the driver's checks, recorded.

:func:`run_protocol` writes the :class:`~tetrabot_ros.hardware.commission.Protocol`'s
setpoints to a backend through a :class:`~tetrabot_ros.core.safety.Supervisor`, the
pressure driver's checks (range, slew limit), and always ends with the safe pressure,
whether the run completes, fails or is interrupted.
"""

from dataclasses import dataclass

import numpy as np

from ..model.topology import CHANNELS

#: Writes in a row without a measurement before the run gives up (a CAN board's first
#: status frames may take a few).
NO_READING_LIMIT = 25


@dataclass
class Record:
    """
    A run: times [s from its start], setpoints written and measured pressures (n, 12) [Pa].

    ``motion``: what a motion sensor gave at each write (n, 3), or None.
    """

    t: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray
    motion: np.ndarray = None


def run_protocol(backend, supervisor, protocol, clock, sleep, progress=None, probe=None):
    """
    Run ``protocol`` on ``backend`` through ``supervisor``; return the Record.

    ``clock()`` gives seconds and ``sleep(s)`` waits (a simulated pair in tests);
    ``progress(channel)`` is called as each channel's step begins; ``probe()``, if given,
    is sampled after each read (the motion sensor). The last write, on every way out
    (KeyboardInterrupt included), is the safe pressure.
    """
    t, commanded, measured, motion = [], [], [], []
    start = clock()
    steps = int(round(protocol.duration_s * protocol.rate_hz)) + 1
    starts = {int(round(protocol.step_times(k)[0] * protocol.rate_hz)): k
              for k in range(CHANNELS)}
    missing = 0
    try:
        for i in range(steps):
            wait = start + i / protocol.rate_hz - clock()
            if wait > 0:
                sleep(wait)
            if progress and i in starts:
                progress(starts[i])
            now = clock()
            if not supervisor.command(protocol.setpoints_pa(now - start), now):
                raise ValueError(f'the driver checks refused a step: {supervisor.last_refusal}')
            out = supervisor.step(now)
            backend.write(out)
            reading = backend.read()
            missing = missing + 1 if reading is None else 0
            if missing > NO_READING_LIMIT:
                raise ValueError(f'the {backend.name} backend gives no measured pressures: '
                                 'commissioning needs the monitor read-back (nidaqmx: set '
                                 'nidaqmx.ai_channels)')
            t.append(now - start)
            commanded.append(out)
            measured.append(np.full(CHANNELS, np.nan) if reading is None else reading)
            if probe is not None:
                motion.append(probe())
    finally:
        backend.write(supervisor.go_safe())
    return Record(np.array(t), np.array(commanded), np.array(measured),
                  np.array(motion) if probe is not None else None)
