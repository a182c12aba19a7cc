"""
Write MCAP bags as rosbag2's MCAP storage plugin writes them.

Layout (mcap.dev spec, ``ros2`` profile; rosbag2_storage_mcap ``mcap_storage.cpp``):
header profile ``ros2``; one schema per type (name ``pkg/msg/Type``, encoding
``ros2msg``, the full definition text); one channel per topic (message encoding
``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``); messages with
log time = receive time and publish time = send time; a metadata record
``rosbag2`` with ``serialized_metadata``; and the summary (schemas, channels,
statistics, chunk and metadata indexes). A bag directory ``NAME/`` holds
``NAME_0.mcap`` and ``metadata.yaml`` (version 9), as ``ros2 bag record -s mcap``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence, Union

from tetrabot_ros.bag.metadata import bag_info, dump_info, write_metadata_yaml
from tetrabot_ros.bag.msgdefs import message_definition, normalize_type, type_description_hash
from tetrabot_ros.bag.qos import dump_profiles, normalize_profile

COMPRESSIONS = ('zstd', 'lz4', 'none')
_COMPRESSION_MODULES = {'zstd': ('zstandard',), 'lz4': ('lz4',), 'none': ()}


@dataclass
class TopicInfo:
    """One topic of a bag: what rosbag2 calls TopicMetadata, plus its message count."""

    name: str
    msg_type: str
    serialization_format: str = 'cdr'
    qos_profiles: List[Dict[str, Any]] = field(default_factory=list)
    type_hash: str = ''
    definition: str = ''
    definition_encoding: str = 'ros2msg'
    message_count: int = 0


def default_bag_name(now: Optional[float] = None) -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS``, the name ``ros2 bag record`` gives a new bag."""
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S', time.localtime(now))


def _library_name():
    from importlib.metadata import PackageNotFoundError, version
    try:
        mcap_version = version('mcap')
    except PackageNotFoundError:  # pragma: no cover - mcap is imported below anyway
        mcap_version = '?'
    return f'tetrabot_ros (mcap-python/{mcap_version})'


def _make_folder(path, empty=False):
    """Create folder ``path`` (and parents); with ``empty``, an existing one must be empty."""
    try:
        if path.is_dir():
            if empty and any(path.iterdir()):
                raise FileExistsError(f'output folder {path} already exists and is not empty')
            return
        if os.path.lexists(path):
            raise FileExistsError(f'cannot create the folder {path}: it exists and is not a '
                                  'folder')
        path.mkdir(parents=True)
    except FileExistsError:
        raise
    except OSError as err:
        raise type(err)(f'cannot create the folder {path}: {err.strerror or err}') from None


class BagWriter:
    """
    Record messages (already CDR-serialized) into an MCAP bag.

    ``path`` is a bag directory to create (it must not exist or be empty), which
    gets ``<name>_0.mcap`` and ``metadata.yaml``; or a path ending in ``.mcap``,
    written alone (its metadata is only in the file's ``rosbag2`` record).
    ``compression`` is ``zstd``, ``lz4`` or ``none`` (per chunk). Use as a
    context manager or call :meth:`close`; until then the summary, the
    ``rosbag2`` record and ``metadata.yaml`` are not written, but every chunk
    already flushed can be read back by :func:`tetrabot_ros.bag.open_bag`.
    """

    def __init__(self, path: Union[str, os.PathLike[str]], compression: str = 'zstd',
                 chunk_size: int = 1024 * 1024, search_paths: Optional[Sequence[str]] = None,
                 ros_distro: Optional[str] = None,
                 custom_data: Optional[Dict[str, str]] = None,
                 max_file_size: int = 0, max_file_duration_s: float = 0.0) -> None:
        """Create the bag at ``path``; raise FileExistsError if it exists, ValueError if bad."""
        from tetrabot_ros.bag import require_extra

        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {COMPRESSIONS}, not {compression!r}')
        require_extra('mcap', *_COMPRESSION_MODULES[compression])
        from mcap.well_known import Profile
        from mcap.writer import CompressionType, Writer

        if max_file_size < 0 or max_file_duration_s < 0:
            raise ValueError('the maximum file size and duration must not be negative')
        path = Path(path)
        if path.suffix == '.mcap':
            if max_file_size or max_file_duration_s:
                raise ValueError(f'{path}: a single .mcap file cannot be split; give a bag '
                                 'directory to split into files')
            self.directory = None
            self.mcap_path = path
            if os.path.lexists(path):
                raise FileExistsError(f'{path} already exists')
            _make_folder(path.parent)
        else:
            _make_folder(path, empty=True)
            self.directory = path
            self.mcap_path = path / f'{path.name}_0.mcap'
        self._search_paths = search_paths
        self._ros_distro = ros_distro
        self._custom_data = custom_data
        self._max_size = int(max_file_size)
        self._max_duration_ns = int(round(max_file_duration_s * 1e9))
        self._mcap = (Writer, Profile.ROS2, chunk_size, {
            'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
            'none': CompressionType.NONE}[compression])
        self.topics: Dict[str, TopicInfo] = {}
        self._channels: Dict[str, int] = {}
        self._schemas: Dict[str, Any] = {}
        self._sequence: Dict[str, int] = {}
        self.start_ns: Optional[int] = None
        self.end_ns: Optional[int] = None
        self.files: List[Dict[str, Any]] = []   # per file: path, start, end, count
        self.closed = False
        self.info: Optional[Dict[str, Any]] = None
        self._open_file(self.mcap_path)

    def _open_file(self, mcap_path):
        """Start ``mcap_path`` (a new file of the bag) with every schema and channel so far."""
        writer_class, profile, chunk_size, kind = self._mcap
        try:
            self._stream = open(mcap_path, 'xb')
        except OSError as err:
            raise type(err)(f'cannot write {mcap_path}: {err.strerror or err}') from None
        self.mcap_path = mcap_path
        self._writer = writer_class(self._stream, chunk_size=chunk_size, compression=kind)
        self._writer.start(profile=profile, library=_library_name())
        self.files.append({'path': mcap_path.name, 'start': None, 'end': None, 'count': 0})
        self._file_bytes, self._seen_tell = 0, 0
        for msg_type, (_, encoding, definition) in self._schemas.items():
            self._register_schema(msg_type, encoding, definition)
        for name, info in self.topics.items():
            self._register_channel(info)

    def _register_schema(self, msg_type, encoding, definition):
        schema_id = self._writer.register_schema(
            name=msg_type, encoding=encoding, data=definition.encode('utf-8'))
        self._schemas[msg_type] = (schema_id, encoding, definition)

    def _register_channel(self, info):
        self._channels[info.name] = self._writer.register_channel(
            topic=info.name, message_encoding=info.serialization_format,
            schema_id=self._schemas[info.msg_type][0],
            metadata={'offered_qos_profiles': dump_profiles(info.qos_profiles),
                      'topic_type_hash': info.type_hash})

    def _file_size(self):
        """Bytes of the current file, counting the chunk in progress uncompressed."""
        tell = self._stream.tell()
        if tell != self._seen_tell:   # a chunk went out: what was pending is in the file
            self._seen_tell, self._file_bytes = tell, 0
        return tell + self._file_bytes

    def _should_split(self, log_time_ns):
        current = self.files[-1]
        if not current['count']:
            return False
        if self._max_duration_ns and log_time_ns - current['start'] >= self._max_duration_ns:
            return True
        return bool(self._max_size) and self._file_size() >= self._max_size

    def _finish_file(self):
        """Write the current file's ``rosbag2`` record and summary, and close it."""
        self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_info(self._info())})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()

    def _split(self):
        """Close the current file and go on in ``NAME_<n+1>.mcap`` (rosbag2's split)."""
        self._finish_file()
        self._open_file(self.directory / f'{self.directory.name}_{len(self.files)}.mcap')

    def _info(self):
        return bag_info(list(self.topics.values()),
                        [(f['path'], f['start'] or 0, f['end'] or 0, f['count'])
                         for f in self.files],
                        self.start_ns or 0, self.end_ns or 0, self._ros_distro,
                        self._custom_data)

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(t.message_count for t in self.topics.values())

    def add_topic(self, name: str, msg_type: str, qos_profiles: Iterable[Dict[str, Any]] = (),
                  type_hash: Optional[str] = None, definition: Optional[str] = None,
                  definition_encoding: str = 'ros2msg',
                  serialization_format: str = 'cdr') -> TopicInfo:
        """
        Add a topic (an MCAP channel, and the type's schema if new); returns its TopicInfo.

        ``msg_type`` is ``pkg/msg/Type``. ``qos_profiles`` are the publishers' offered
        profiles (dicts, see :mod:`tetrabot_ros.bag.qos`). Without ``definition`` the
        definition text is built from the installed ``.msg`` files (DefinitionNotFound
        if there are none; pass ``definition=''`` to store the type without one,
        as rosbag2 does for types it cannot find). ``type_hash`` defaults to the
        hash rosidl installed for the type, if any.
        """
        self._check_open()
        if name in self.topics:
            raise ValueError(f'topic {name} was already added')
        msg_type = normalize_type(msg_type)
        if msg_type not in self._schemas:
            if definition is None:
                definition_encoding, definition = message_definition(msg_type, self._search_paths)
            elif definition == '':
                definition_encoding = 'unknown'
            self._register_schema(msg_type, definition_encoding, definition)
        _, definition_encoding, definition = self._schemas[msg_type]
        if type_hash is None:
            type_hash = type_description_hash(msg_type, self._search_paths)
        profiles = [normalize_profile(p) for p in qos_profiles]
        info = TopicInfo(name, msg_type, serialization_format, profiles, type_hash, definition,
                         definition_encoding)
        self._register_channel(info)
        self.topics[name] = info
        self._sequence[name] = 0
        return info

    def write(self, topic: str, data: Union[bytes, bytearray, memoryview], log_time_ns: int,
              publish_time_ns: Optional[int] = None, sequence: Optional[int] = None) -> None:
        """Write one serialized message; ``log_time_ns`` is the receive time (ns since epoch)."""
        self._check_open()
        try:
            channel = self._channels[topic]
        except KeyError:
            raise KeyError(f'topic {topic} was not added to the bag') from None
        log_time_ns = int(log_time_ns)
        if (self._max_size or self._max_duration_ns) and self._should_split(log_time_ns):
            self._split()
            channel = self._channels[topic]
        if sequence is None:
            sequence = self._sequence[topic]
        self._sequence[topic] = sequence + 1
        self._writer.add_message(
            channel_id=channel, log_time=log_time_ns, data=bytes(data),
            publish_time=log_time_ns if publish_time_ns is None else int(publish_time_ns),
            sequence=sequence & 0xFFFFFFFF)
        self._file_bytes += len(data) + 31   # the message record's header
        current = self.files[-1]
        current['count'] += 1
        if current['start'] is None or log_time_ns < current['start']:
            current['start'] = log_time_ns
        if current['end'] is None or log_time_ns > current['end']:
            current['end'] = log_time_ns
        self.topics[topic].message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = log_time_ns

    def flush(self) -> None:
        """End the chunk in progress and push it to the file, so a crash cannot lose it."""
        self._check_open()
        flush = getattr(self._writer, 'flush', None)  # mcap >= 1.2
        if flush is not None:
            flush()
        self._stream.flush()

    def close(self) -> Optional[Dict[str, Any]]:
        """Write the ``rosbag2`` record, the summary and ``metadata.yaml``; return the info."""
        if self.closed:
            return self.info
        info = self._info()
        self._finish_file()
        self.closed = True
        if self.directory is not None:
            write_metadata_yaml(self.directory, info)
        self.info = info
        return info

    def _check_open(self):
        if self.closed:
            raise ValueError('the bag is closed')

    def __enter__(self) -> BagWriter:
        """Return the writer; the ``with`` block's end closes it."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the bag, also when the block raised."""
        self.close()
