"""
python-can for the can backend and the simulated board: importing it, opening a bus.

Both ends of the link (:mod:`.canbus` and :mod:`.can_board`) open their bus here,
so a missing python-can or an interface that does not open reads the same.
"""

from .base import BackendUnavailable
from ..install_hint import install_line


def import_can():
    """Return the can module, or raise BackendUnavailable if python-can is missing."""
    try:
        import can
    except ImportError:
        raise BackendUnavailable(
            f'python-can is not installed: install it with {install_line("can", "python3-can")}'
            ', or use the mock (pressure_driver backend:=mock)') from None
    return can


def open_bus(can, interface, channel, bitrate=0):
    """Open a python-can bus; failures become BackendUnavailable."""
    kwargs = {'interface': interface, 'channel': channel}
    if bitrate:
        kwargs['bitrate'] = bitrate
    try:
        return can.Bus(**kwargs)
    except (can.CanError, OSError, ValueError, ImportError) as err:
        raise BackendUnavailable(
            f'cannot open CAN {interface} channel {channel!r}: {err}') from None
