"""
Operator console core: what the browser page may send, who may drive, what it is shown.

Plain Python (no rclpy, no web server); the ``operator_console`` node and its aiohttp
server are thin adapters around it.

* :func:`needs_token`, :func:`token_ok` and :func:`origin_ok`: the access rules
  (loopback only without a token; the WebSocket's Origin must be the page's own).
* :class:`InputGate` validates one page message: JSON of at most
  :data:`MAX_MESSAGE_BYTES`, a known type, axes finite and in [-1, 1], known button
  names, at most ``rate`` messages per second (token bucket). A refused message raises
  :class:`BadInput` and is counted by reason; it never reaches a topic.
* :class:`DriveLock`: one driving page at a time; the first page connected drives,
  the others view until they take control (as twist_mux's locks hand over).
* :func:`joy_arrays` lays a stick and deadman out as sensor_msgs/Joy axes and
  buttons for the joystick mapper's mapping, so the mapper stays the one mapping.
* :func:`state_message` is the JSON the page is sent (its shape is in the README).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
import hmac
import ipaddress
import json
import math
from typing import Any, Dict, Hashable, Iterable, List, Mapping, Optional, Tuple, Union
from urllib.parse import urlsplit

#: Largest page message accepted [bytes].
MAX_MESSAGE_BYTES = 512

#: Buttons of the page, by the name it sends.
BUTTONS = ('estop', 'reset', 'remap_next', 'self_correct', 'take_control',
           'top_limb_1', 'top_limb_2', 'top_limb_3', 'top_limb_4')

#: Buttons only the driving page may press (e-stop and take-control work from any page).
DRIVER_BUTTONS = frozenset(BUTTONS) - {'estop', 'take_control'}

#: Levels of diagnostic_msgs/DiagnosticStatus, by their byte value.
DIAGNOSTIC_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


class BadInput(ValueError):
    """A page message that is refused; ``reason`` is its short counted category."""

    def __init__(self, reason: str, detail: str) -> None:
        """Keep the counted ``reason`` and the human ``detail``."""
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


# --- access -------------------------------------------------------------------------
def is_loopback(host: str) -> bool:
    """Return whether ``host`` (an address or 'localhost') is a loopback address."""
    if host == 'localhost':
        return True
    try:
        return ipaddress.ip_address(host.strip('[]')).is_loopback
    except ValueError:
        return False


def needs_token(host: str) -> bool:
    """Return whether binding ``host`` requires a token (anything but loopback)."""
    return not is_loopback(host)


def token_ok(expected: Optional[str], given: Optional[object]) -> bool:
    """Return whether ``given`` matches ``expected`` (always true when no token is set)."""
    if not expected:
        return True
    return given is not None and hmac.compare_digest(expected.encode(), str(given).encode())


def origin_ok(origin: Optional[str], host: Optional[str]) -> bool:
    """
    Return whether a WebSocket ``Origin`` header may connect to the server at ``host``.

    ``host`` is the request's Host header. A browser always sends Origin, so a page of
    another site (cross-site WebSocket hijacking) is refused; clients that are not
    browsers send none and are judged by the token alone.
    """
    if origin is None:
        return True
    parts = urlsplit(origin)
    return parts.scheme in ('http', 'https') and parts.netloc.lower() == (host or '').lower()


# --- page input ---------------------------------------------------------------------
@dataclass(frozen=True)
class Stick:
    """The page's stick: ``x`` right, ``y`` forward, both in [-1, 1], and the deadman."""

    x: float = 0.0
    y: float = 0.0
    deadman: bool = False


@dataclass(frozen=True)
class Press:
    """A button of :data:`BUTTONS` pressed on the page."""

    name: str


def _axis(message: Mapping[str, Any], key: str) -> float:
    value = message.get(key, 0.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInput('axis', f'{key} is {value!r}, not a number')
    value = float(value)
    if not math.isfinite(value) or not -1.0 <= value <= 1.0:
        raise BadInput('axis', f'{key} = {value!r} is not finite in [-1, 1]')
    return value


def parse_input(text: Union[str, bytes]) -> Union[Stick, Press]:
    """Return the :class:`Stick` or :class:`Press` of one page message; raise BadInput."""
    if len(text.encode() if isinstance(text, str) else text) > MAX_MESSAGE_BYTES:
        raise BadInput('size', f'message longer than {MAX_MESSAGE_BYTES} bytes')
    try:
        message = json.loads(text)
    except (ValueError, UnicodeDecodeError) as err:
        raise BadInput('json', str(err)) from None
    if not isinstance(message, dict):
        raise BadInput('json', 'a message is a JSON object')
    kind = message.get('type')
    if kind == 'stick':
        deadman = message.get('deadman', False)
        if not isinstance(deadman, bool):
            raise BadInput('stick', f'deadman is {deadman!r}, not true or false')
        return Stick(_axis(message, 'x'), _axis(message, 'y'), deadman)
    if kind == 'button':
        name = message.get('name')
        if name not in BUTTONS:
            raise BadInput('button', f'unknown button {name!r}')
        return Press(name)
    raise BadInput('type', f'unknown message type {kind!r}')


class InputGate:
    """
    Validate and rate-limit the messages of one page.

    At most ``rate`` messages per second on average, bursts of ``burst``; every
    refusal is counted in ``refused`` by its reason.
    """

    def __init__(self, rate: float = 60.0, burst: float = 30) -> None:
        """Allow ``rate`` messages/s with bursts of ``burst``."""
        self.rate = float(rate)
        self.burst = float(burst)
        self._tokens = float(burst)
        self._t: Optional[float] = None
        self.refused: Counter[str] = Counter()

    def accept(self, text: Union[str, bytes], t: float) -> Union[Stick, Press]:
        """Return the parsed message received at time ``t`` [s]; raise BadInput if refused."""
        if self._t is not None:
            self._tokens = min(self.burst, self._tokens + (t - self._t) * self.rate)
        self._t = t
        try:
            if self._tokens < 1.0:
                raise BadInput('rate', f'more than {self.rate:g} messages/s')
            self._tokens -= 1.0
            return parse_input(text)
        except BadInput as err:
            self.refused[err.reason] += 1
            raise


class DriveLock:
    """
    One driving page at a time, handed over explicitly.

    The first page connected while nobody drives becomes the driver; the others view.
    :meth:`take` hands driving to another page; the driver leaving frees the lock
    without giving it to a viewer (a viewer drives only after asking).
    """

    def __init__(self) -> None:
        """Start with nobody driving."""
        self.driver: Optional[Hashable] = None

    def join(self, client: Hashable) -> bool:
        """Register a new page; return whether it drives."""
        if self.driver is None:
            self.driver = client
        return self.driver == client

    def take(self, client: Hashable) -> Optional[Hashable]:
        """Make ``client`` the driver; return the page that drove before (or None)."""
        previous, self.driver = self.driver, client
        return previous if previous != client else None

    def leave(self, client: Hashable) -> bool:
        """Forget ``client``; return whether it was driving."""
        if self.driver == client:
            self.driver = None
            return True
        return False

    def drives(self, client: Hashable) -> bool:
        """Return whether ``client`` is the driver."""
        return self.driver is not None and self.driver == client


# --- output to the joystick mapper ----------------------------------------------------
def joy_arrays(stick: Stick, axis_sigma_x: int, axis_sigma_y: int, enable_button: int,
               button_count: int = 0) -> Tuple[List[float], List[int]]:
    """
    Return (axes, buttons) of a sensor_msgs/Joy for the mapper's axis and button indices.

    ``button_count``: at least this many buttons (the mapper refuses a Joy without every
    button it assigns); all are up but the enable button.
    sensor_msgs/Joy gives +1 for a stick pushed left and up, so the page's x (right)
    changes sign; ``enable_button`` (-1: none) is pressed while the deadman is held.
    The stick counts only while the deadman is held.
    """
    axes = [0.0] * (max(axis_sigma_x, axis_sigma_y) + 1)
    buttons = [0] * max(enable_button + 1, button_count)
    if stick.deadman:
        axes[axis_sigma_x], axes[axis_sigma_y] = -stick.x, stick.y
        if enable_button >= 0:
            buttons[enable_button] = 1
    return axes, buttons


# --- output to the page -------------------------------------------------------------
def _finite_or_none(value: float) -> Optional[float]:
    value = float(value)
    return value if math.isfinite(value) else None


def _bars(pascals: Optional[Iterable[float]]) -> Optional[List[Optional[float]]]:
    """Return pressures [Pa] in bar (non-finite ones None), or None for None."""
    from ..model.pressure import PA_PER_BAR

    if pascals is None:
        return None
    return [None if _finite_or_none(p) is None else float(p) / PA_PER_BAR for p in pascals]


def state_message(gait: Optional[Mapping[str, float]] = None, orientation: Any = None,
                  commanded: Optional[Iterable[float]] = None,
                  measured: Optional[Iterable[float]] = None,
                  limits_bar: Optional[Iterable[float]] = None,
                  diagnostics: Optional[Tuple[int, str, str]] = None,
                  obstacle: Optional[Tuple[float, float]] = None, driving: bool = False,
                  clients: int = 0, refused: Optional[Mapping[str, int]] = None,
                  notice: str = '', joy_ready: bool = False) -> str:
    """
    Return the JSON text of one state update for the page.

    ``gait``: {name: value} of ``gait/state``; ``orientation``: the dict of the
    ``orientation`` topic's JSON; ``commanded``/``measured``: 12 pressures [Pa] in
    physical order; ``limits_bar``: (min, max); ``diagnostics``: (level, name,
    message); ``obstacle``: (range [m], age [s]); ``driving``: whether this page
    drives; ``clients``: pages connected; ``refused``: {reason: count} of this page;
    ``notice``: the last action's outcome; ``joy_ready``: whether the stick can drive.
    Absent inputs are null; non-finite numbers (an infinite range) become null.
    """
    state: Dict[str, Any] = {
        'type': 'state', 'driving': bool(driving), 'clients': int(clients),
        'refused': dict(refused or {}), 'notice': str(notice), 'joy_ready': bool(joy_ready)}
    if gait:
        from ..interfaces import MODES, STATE_NAMES
        from ..model.topology import ROLES

        values = {k: float(v) for k, v in gait.items() if k in STATE_NAMES}
        mode = int(values.get('mode', 0))
        state['gait'] = {
            'mode': MODES[mode].value if 0 <= mode < len(MODES) else None,
            'orientation': int(values.get('orientation', 0)),
            'rho': {r: values.get('rho_' + r, 0.0) for r in ROLES},
            'remapping': bool(values.get('remapping', 0.0)),
            'self_correcting': bool(values.get('self_correcting', 0.0)),
            'estop': bool(values.get('estop', 0.0)),
            'saturated': int(values.get('saturated', 0.0)),
            'limited': int(values.get('limited', 0.0)),
        }
    else:
        state['gait'] = None
    state['orientation'] = orientation
    state['pressures'] = {'commanded_bar': _bars(commanded), 'measured_bar': _bars(measured),
                          'limits_bar': None if limits_bar is None else
                          [float(b) for b in limits_bar]}
    if diagnostics is None:
        state['diagnostics'] = None
    else:
        level, name, message = diagnostics
        state['diagnostics'] = {'level': DIAGNOSTIC_LEVELS.get(int(level), 'STALE'),
                                'name': name, 'message': message}
    state['obstacle'] = None if obstacle is None else {
        'range_m': _finite_or_none(obstacle[0]), 'age_s': float(obstacle[1])}
    return json.dumps(state)
