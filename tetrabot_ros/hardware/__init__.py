"""
Regulator backends: one small interface, chosen by name like python-can's interfaces.

``create_backend('mock', channel_map, tau_s=0.1)`` imports the backend's module
only when it is asked for, so a missing python-can or nidaqmx only matters to
the backend that needs it. No rclpy here.
"""

import importlib

from .base import Backend, BackendError, BackendUnavailable, LinkLost, Option
from .channels import ChannelConfigError, ChannelMap, load_channel_map

BACKENDS = {
    'mock': ('tetrabot_ros.hardware.mock', 'MockBackend'),
    'nidaqmx': ('tetrabot_ros.hardware.daqmx', 'NidaqmxBackend'),
    'can': ('tetrabot_ros.hardware.canbus', 'CanBackend'),
    'sim': ('tetrabot_ros.hardware.sim', 'SimBackend'),
}

__all__ = ['BACKENDS', 'Backend', 'BackendError', 'BackendUnavailable', 'ChannelConfigError',
           'ChannelMap', 'LinkLost', 'Option', 'backend_class', 'create_backend',
           'load_channel_map']


def backend_class(name):
    """Return the Backend subclass registered as ``name``."""
    try:
        module, cls = BACKENDS[name]
    except KeyError:
        raise BackendUnavailable(
            f'unknown backend {name!r}; choose one of {", ".join(sorted(BACKENDS))}') from None
    return getattr(importlib.import_module(module), cls)


def create_backend(name, channel_map, **options):
    """Open backend ``name`` with ``options`` (unknown names or wrong types raise)."""
    cls = backend_class(name)
    unknown = set(options) - set(cls.options)
    if unknown:
        raise BackendUnavailable(f'backend {name!r} has no option(s) {", ".join(sorted(unknown))}')
    values = {}
    for key, option in cls.options.items():
        value = options.get(key, option.default)
        kind = type(option.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise BackendUnavailable(
                f'{name}.{key} must be {kind.__name__}, got {type(value).__name__}')
        values[key] = value
    return cls(channel_map, **values)
