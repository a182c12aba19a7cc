"""
MCAP bags as rosbag2 writes them: record, read (also broken files) and replay timing.

Pure Python, no rclpy; needs the ``bag`` extra (mcap, zstandard, lz4). Names are
loaded on first use, so importing ``tetrabot_ros.bag`` stays light::

    from tetrabot_ros.bag import BagWriter, open_bag

    with BagWriter('run1', compression='zstd') as bag:       # run1/run1_0.mcap + metadata.yaml
        bag.add_topic('/cmd', 'std_msgs/msg/Float64MultiArray', qos_profiles=[qos_profile()])
        bag.write('/cmd', cdr_bytes, log_time_ns)
    reader = open_bag('run1')                                # or a bare .mcap, or rosbag2's bags
    for topic, type_name, data, log_time_ns, publish_time_ns in reader:
        ...
    print(reader.problems)                                   # where a broken file broke
"""

import importlib

from ..install_hint import install_line

_EXPORTS = {
    'BagWriter': 'writer', 'TopicInfo': 'writer', 'default_bag_name': 'writer',
    'open_bag': 'reader', 'BagReader': 'reader', 'BagMessage': 'reader',
    'BagProblem': 'reader',
    'ReplayScheduler': 'schedule', 'paced': 'schedule', 'parse_remaps': 'schedule',
    'format_progress': 'schedule',
    'message_definition': 'msgdefs', 'type_description_hash': 'msgdefs',
    'DefinitionNotFound': 'msgdefs', 'normalize_type': 'msgdefs',
    'qos_profile': 'qos', 'dump_profiles': 'qos', 'load_profiles': 'qos',
    'adapt_request_to_offers': 'qos', 'adapt_offer_to_recorded_offers': 'qos',
    'read_metadata_yaml': 'metadata',
}
__all__ = sorted(_EXPORTS) + ['BagExtraMissing', 'install_command', 'require_extra']

#: The ``bag`` extra: what to import for each part -> (module, pip name, rosdep key).
EXTRA = {'mcap': ('mcap', 'mcap', 'python3-mcap-pip'),
         'mcap_ros2': ('mcap_ros2', 'mcap-ros2-support', 'python3-mcap-ros2-support-pip'),
         'zstandard': ('zstandard', 'zstandard', 'python3-zstandard'),
         'lz4': ('lz4.frame', 'lz4', 'python3-lz4')}


def install_command():
    """Return the command that installs the ``bag`` extra here (pip, or rosdep on a lab PC)."""
    return install_line('bag', *(key for _, _, key in EXTRA.values()))


class BagExtraMissing(OSError):
    """A package of the ``bag`` extra is not installed (the message says how to install it)."""


def require_extra(*parts):
    """
    Import the ``parts`` of the bag extra (default: all of :data:`EXTRA`).

    Raises BagExtraMissing, with a one-line message naming what is missing and the
    install command, if one does not import.
    """
    missing = []
    for part in parts or EXTRA:
        module, pip_name, _ = EXTRA[part]
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(pip_name)
    if missing:
        raise BagExtraMissing(
            f'{" and ".join(missing)} not installed, which bags need: install them with '
            f'{install_command()}')


def __getattr__(name):
    """Import the module that defines ``name`` on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(importlib.import_module(f'{__name__}.{module}'), name)
