"""
DDS domains for the tools, tests and benchmarks that start a graph (no rclpy).

Every run that starts nodes gets a ``ROS_DOMAIN_ID`` of its own, reserved with
``domain_coordinator`` (the helper launch_testing uses): ids 1-100, inside ROS's
safe range 0-101 on Linux, and no two concurrent runs on one machine share one.
Discovery stays on loopback.
"""

import contextlib
import os

from ..install_hint import install_line


@contextlib.contextmanager
def reserved_domain():
    """Reserve a free ROS_DOMAIN_ID (1-100) for the ``with`` block and yield it."""
    try:
        from domain_coordinator import domain_id
    except ImportError as err:  # pragma: no cover - depends on the install
        raise RuntimeError('domain_coordinator is not installed: install it with '
                           f'{install_line("ros", "domain_coordinator")}') from err
    with domain_id() as domain:
        yield domain


@contextlib.contextmanager
def domain_for_run():
    """Yield the user's ROS_DOMAIN_ID if one is set, else one reserved for the block."""
    if os.environ.get('ROS_DOMAIN_ID'):
        yield int(os.environ['ROS_DOMAIN_ID'])
    else:
        with reserved_domain() as domain:
            yield domain


def loopback_env(domain, base=None):
    """Return a copy of ``base`` (default os.environ) on ``domain``, discovery on loopback only."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('PYTHONUNBUFFERED', '1')
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env
