"""
NI-DAQmx access shared by the regulator backend and the joystick source.

Turns the ways DAQmx can be missing (no Python package, no NI driver, no card)
into BackendUnavailable with a message that says which and what to do.
"""

from .base import BackendError, BackendUnavailable
from ..install_hint import install_line

_NO_DRIVER = ('NI-DAQmx driver not found: install NI-DAQmx (`python -m nidaqmx installdriver`) '
              'on the machine with the card, or use the mock (pressure_driver backend:=mock, '
              'daq_joystick source:=mock)')


def import_nidaqmx():
    """Return the nidaqmx module, or raise BackendUnavailable if it is not installed."""
    try:
        import nidaqmx
        import nidaqmx.constants  # noqa: F401
        import nidaqmx.errors  # noqa: F401
        import nidaqmx.utils  # noqa: F401
    except ImportError:
        raise BackendUnavailable(
            'the nidaqmx Python package is not installed: install it with '
            f'{install_line("daq", "python3-nidaqmx-pip")}, or use the mock '
            '(pressure_driver backend:=mock, daq_joystick source:=mock)') from None
    return nidaqmx


def physical_channels(nidaqmx, spec, needed, what):
    """Return the channel names in ``spec`` (e.g. ``Dev1/ao0:11``), at least ``needed``."""
    names = nidaqmx.utils.unflatten_channel_string(spec)
    if len(names) < needed:
        raise BackendUnavailable(f'{what} {spec!r} names {len(names)} channels, need {needed}')
    return names


def open_task(nidaqmx, add_channels, what):
    """Create a Task, call ``add_channels(task)``; DAQmx failures become BackendUnavailable."""
    try:
        task = nidaqmx.Task()
    except nidaqmx.errors.DaqNotFoundError:
        raise BackendUnavailable(_NO_DRIVER) from None
    except nidaqmx.errors.Error as err:
        raise BackendUnavailable(f'NI-DAQmx cannot create a task for {what}: {err}') from None
    try:
        add_channels(task)
    except nidaqmx.errors.Error as err:
        task.close()
        raise BackendUnavailable(
            f'NI-DAQmx cannot open {what} (is the card installed and named as configured?): '
            f'{err}') from None
    return task


def call(nidaqmx, what, fn, *args, **kwargs):
    """Return ``fn(*args, **kwargs)``; a DAQmx error becomes BackendError."""
    try:
        return fn(*args, **kwargs)
    except nidaqmx.errors.Error as err:
        raise BackendError(f'NI-DAQmx {what} failed: {err}') from None
