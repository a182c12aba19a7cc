"""
The ``sim`` backend: the regulators are the MuJoCo twin, in the ``twin`` node's process.

The driver and the twin talk over a local UNIX datagram socket, not DDS, so the safety
path does not depend on discovery or QoS. One fixed little-endian frame each way
(:data:`FRAME`: a 4-byte kind, a sequence number, 12 float64 pressures in Pa, physical
channel order):

- ``"SET "`` carries 12 setpoints; ``"GET "`` asks for the measured pressures (values 0);
- the twin answers ``MEAS`` with the regulator outputs it simulates, or ``REFU`` when
  it refused the setpoints (values then 0).

A request unanswered within ``timeout_s``, or a socket with nobody behind it, means the
twin died or hangs: :class:`~.base.LinkLost`, which the driver turns into its
backend-loss handling (safe state, ERROR diagnostic, exit 1). :class:`TwinServer` is
the twin's end. No rclpy and no MuJoCo here.
"""

import os
import socket as _socket
import struct
import time

import numpy as np

from .base import Backend, BackendError, BackendUnavailable, LinkLost, Option
from ..model.topology import CHANNELS

#: kind, sequence number, 12 pressures [Pa].
FRAME = struct.Struct(f'<4sI{CHANNELS}d')
SET, GET, MEAS, REFUSED = b'SET ', b'GET ', b'MEAS', b'REFU'


def twin_address(name=''):
    """
    Return the socket address of the twin called ``name``.

    A name starting with ``/`` is a filesystem path; any other name is a Linux abstract
    socket (no file to clean up). '' is ``tetrabot-twin-<ROS_DOMAIN_ID>``, so graphs on
    different domains do not meet.
    """
    if not name:
        name = f'tetrabot-twin-{os.environ.get("ROS_DOMAIN_ID", "0") or "0"}'
    return name if name.startswith('/') else '\0' + name


def _shown(address):
    return address.replace('\0', '@')


class SimBackend(Backend):
    """Setpoints to the twin node, measured pressures back, over a UNIX datagram socket."""

    name = 'sim'
    options = {
        'socket': Option('', "the twin node's socket: '' is tetrabot-twin-N on ROS_DOMAIN_ID N "
                             '(abstract); a name starting with / is a path'),
        'timeout_s': Option(0.5, 'no answer from the twin for this long: backend lost', 's'),
        'connect_timeout_s': Option(30.0, 'wait this long at start-up for the twin to answer',
                                    's'),
    }

    def __init__(self, channel_map, socket='', timeout_s=0.5, connect_timeout_s=30.0):
        super().__init__(channel_map)
        for key, value in (('timeout_s', timeout_s), ('connect_timeout_s', connect_timeout_s)):
            if not (np.isfinite(value) and value > 0.0):
                raise BackendUnavailable(f'sim.{key} must be a finite number > 0, got {value}')
        self.address = twin_address(socket)
        self.timeout_s = timeout_s
        self._seq = 0
        self.measured = None
        self._sock = _socket.socket(_socket.AF_UNIX, _socket.SOCK_DGRAM)
        self._sock.bind('')          # Linux autobind: an abstract address the twin replies to
        deadline = time.monotonic() + connect_timeout_s
        while True:
            try:
                self.measured = self._request(GET)
                return
            except LinkLost as err:
                if time.monotonic() >= deadline:
                    self._sock.close()
                    raise BackendUnavailable(
                        f'sim: no twin answers on {_shown(self.address)} within '
                        f'{connect_timeout_s} s ({err}); start it first: ros2 run tetrabot_ros '
                        'twin (or launch with backend:=sim)') from None
                time.sleep(0.1)

    def _request(self, kind, values=None):
        """Send one frame, return the 12 pressures of its answer; LinkLost if none comes."""
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        payload = np.zeros(CHANNELS) if values is None else values
        try:
            self._sock.sendto(FRAME.pack(kind, self._seq, *payload), self.address)
        except (ConnectionRefusedError, FileNotFoundError) as err:
            raise LinkLost(f'sim: the twin is gone ({err.strerror})') from None
        except OSError as err:
            raise LinkLost(f'sim: cannot send to the twin: {err.strerror or err}') from None
        deadline = time.monotonic() + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0.0:
                raise LinkLost(f'sim: the twin did not answer within {self.timeout_s} s')
            self._sock.settimeout(left)
            try:
                data = self._sock.recv(FRAME.size + 1)
            except TimeoutError:
                continue
            except OSError as err:
                raise LinkLost(f'sim: the twin is gone ({err.strerror or err})') from None
            if len(data) != FRAME.size:
                continue
            reply, seq, *pressures = FRAME.unpack(data)
            if seq != self._seq:
                continue                 # the late answer to an earlier request
            if reply == REFUSED:
                raise BackendError('sim: the twin refused the setpoints (outside its '
                                   'pressure_min_bar..pressure_max_bar or not finite)')
            if reply != MEAS:
                raise BackendError(f'sim: unexpected answer {reply!r} from the twin')
            return np.array(pressures)

    def write(self, pressures_pa):
        """Send the 12 setpoints [Pa]; LinkLost if the twin does not answer in time."""
        values = np.asarray(pressures_pa, dtype=float).reshape(-1)
        if values.shape != (CHANNELS,):
            raise BackendError(f'sim: {values.size} setpoints, expected {CHANNELS}')
        self.measured = self._request(SET, values)

    def read(self):
        """Return the regulator outputs the twin simulates now [Pa]."""
        self.measured = self._request(GET)
        return self.measured

    def close(self):
        """Close the socket; the twin keeps the last setpoints, as regulators do."""
        self._sock.close()


class TwinServer:
    """
    The twin's end of the socket: answers each request with ``handler(kind, values)``.

    ``handler`` gets SET or GET and the 12 pressures [Pa] and returns the 12 measured
    pressures [Pa], raising ValueError to refuse the setpoints.
    """

    def __init__(self, name=''):
        """Bind the socket; BackendUnavailable if another twin holds the address."""
        self.address = twin_address(name)
        self._sock = _socket.socket(_socket.AF_UNIX, _socket.SOCK_DGRAM)
        try:
            self._sock.bind(self.address)
        except OSError as err:
            self._sock.close()
            raise BackendUnavailable(
                f'twin: cannot serve on {_shown(self.address)} ({err.strerror or err}): is '
                'another twin running on this ROS_DOMAIN_ID? Set its socket parameter (and '
                "the driver's sim.socket) to another name") from None

    def serve_once(self, handler, timeout_s=0.1):
        """Answer at most one request arriving within ``timeout_s``; return whether one came."""
        self._sock.settimeout(timeout_s)
        try:
            data, peer = self._sock.recvfrom(FRAME.size + 1)
        except TimeoutError:
            return False
        if len(data) != FRAME.size:
            return True                  # not ours: no answer
        kind, seq, *values = FRAME.unpack(data)
        if kind not in (SET, GET):
            return True
        try:
            reply, out = MEAS, handler(kind, np.array(values))
        except ValueError:
            reply, out = REFUSED, np.zeros(CHANNELS)
        try:
            self._sock.sendto(FRAME.pack(reply, seq, *out), peer)
        except OSError:
            pass                         # the driver went away; it will ask again
        return True

    def close(self):
        """Stop serving; a path socket's file is removed."""
        self._sock.close()
        if not self.address.startswith('\0'):
            try:
                os.unlink(self.address)
            except FileNotFoundError:
                pass
