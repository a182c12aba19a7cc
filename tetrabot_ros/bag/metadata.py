"""
rosbag2 bag metadata, version 9: ``metadata.yaml`` and the MCAP ``rosbag2`` record.

``metadata.yaml`` is ``{rosbag2_bagfile_information: INFO}``; the MCAP plugin also
stores the YAML of INFO itself in a metadata record named ``rosbag2`` under the key
``serialized_metadata`` (rosbag2_storage ``yaml.hpp`` encoding, fields in its order).
"""

import os
from pathlib import Path

from tetrabot_ros.bag.qos import load_profiles, normalize_profile
import yaml

METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
DEFAULT_ROS_DISTRO = 'jazzy'


def _span(count, start_ns, end_ns):
    """Return (start, duration) in ns of ``count`` messages from ``start_ns`` to ``end_ns``."""
    if not count:
        return 0, 0
    return int(start_ns), max(0, int(end_ns) - int(start_ns))


def bag_info(topics, files, start_ns, end_ns, ros_distro=None, custom_data=None):
    """
    Return the ``rosbag2_bagfile_information`` mapping of an MCAP bag.

    ``topics`` is a sequence of objects with ``name``, ``msg_type``,
    ``serialization_format``, ``qos_profiles``, ``type_hash`` and ``message_count``;
    ``files`` one ``(relative path, start ns, end ns, message count)`` per file,
    in order (a split recording has several).
    """
    count = sum(t.message_count for t in topics)
    start, duration = _span(count, start_ns, end_ns)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t.name,
                'type': t.msg_type,
                'serialization_format': t.serialization_format,
                'offered_qos_profiles': [normalize_profile(p) for p in t.qos_profiles],
                'type_description_hash': t.type_hash,
            }, 'message_count': t.message_count}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [path for path, *_ in files],
        'files': [{'path': path,
                   'starting_time': {'nanoseconds_since_epoch': _span(n, first, last)[0]},
                   'duration': {'nanoseconds': _span(n, first, last)[1]},
                   'message_count': n}
                  for path, first, last, n in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ros_distro or os.environ.get('ROS_DISTRO') or DEFAULT_ROS_DISTRO,
    }


def dump_info(info):
    """YAML text of a bag info mapping (the ``serialized_metadata`` value)."""
    return yaml.safe_dump(info, sort_keys=False, default_flow_style=False)


def write_metadata_yaml(directory, info):
    """Write ``directory/metadata.yaml`` atomically (temporary file, then rename)."""
    path = Path(directory) / METADATA_FILE
    tmp = path.with_name(METADATA_FILE + '.tmp')
    with open(tmp, 'w', encoding='utf-8') as stream:
        stream.write(dump_info({'rosbag2_bagfile_information': info}))
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)
    return path


def parse_info(text, source='metadata'):
    """
    Parse metadata YAML (with or without the top-level key) into the info mapping.

    Raises ValueError naming ``source`` if it is not rosbag2 metadata.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f'{source}: not YAML: {err}') from None
    if isinstance(data, dict) and 'rosbag2_bagfile_information' in data:
        data = data['rosbag2_bagfile_information']
    if not isinstance(data, dict) or 'version' not in data:
        raise ValueError(f'{source}: not rosbag2 bag metadata')
    return data


def read_metadata_yaml(path):
    """Read the info mapping of a bag directory's (or the given) ``metadata.yaml``."""
    path = Path(path)
    if path.is_dir():
        path = path / METADATA_FILE
    return parse_info(path.read_text(encoding='utf-8'), str(path))


def topic_qos_from_info(info):
    """``{topic: [profiles]}`` from an info mapping of any version (4 and later)."""
    result = {}
    for entry in info.get('topics_with_message_count') or []:
        meta = entry.get('topic_metadata') or {}
        try:
            result[meta['name']] = load_profiles(meta.get('offered_qos_profiles'))
        except (KeyError, ValueError):
            continue
    return result
