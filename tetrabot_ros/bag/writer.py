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
import struct
import time
from typing import Any, BinaryIO, Callable, Dict, Iterable, List, Optional, Sequence, Union
import zlib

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


_MAGIC = b'\x89MCAP0\r\n'
_MESSAGE = struct.Struct('<BQHIQQ')   # opcode 0x05, length, channel, sequence, log, publish


def _compressor(compression: str) -> Callable[[bytes], bytes]:
    """Return the chunk compressor mcap's writer uses for ``compression``."""
    if compression == 'zstd':
        import zstandard
        return zstandard.compress
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.compress
    return bytes


class McapStream:
    """
    Write an MCAP file: the same bytes as ``mcap.writer.Writer`` with its defaults, faster.

    Same methods, same records (chunked; schemas and channels in the chunk and repeated
    in the summary; message, chunk and metadata indexes; statistics; summary offsets;
    chunk and summary CRCs). mcap's writer builds each message record with about twenty
    Python calls; here a message is one ``struct`` pack appended to the open chunk's
    ``bytearray`` and one index append, and the chunk's times and counts are taken
    when it is closed. Records written once per chunk or file use mcap's own record
    classes. ``compression`` is ``zstd``, ``lz4`` or ``none``.
    """

    def __init__(self, stream: BinaryIO, chunk_size: int = 1024 * 1024,
                 compression: str = 'zstd') -> None:
        """Write to ``stream`` (binary, at its start); chunks close past ``chunk_size`` bytes."""
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = '' if compression == 'none' else compression
        self._compress = _compressor(compression)
        self._chunk = bytearray()
        self._index: Dict[int, List[int]] = {}   # channel: [log time, offset, log time, ...]
        self._chunk_extra = 0   # bytes of schema and channel records in the open chunk
        self._schemas: List[Any] = []
        self._channels: List[Any] = []
        self._counts: Dict[int, int] = {}
        self._chunk_indexes: List[Any] = []
        self._metadata_indexes: List[Any] = []
        self._closed_count = 0
        self._times: List[int] = []   # start and end log time of each closed chunk

    def _put(self, record: Any, chunk: bool = False) -> int:
        """Append mcap record object ``record`` to the file, or the open chunk; its length."""
        from mcap.data_stream import RecordBuilder
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        if chunk:
            self._chunk += data
        else:
            self._stream.write(data)
        return len(data)

    def start(self, profile: str = '', library: str = '') -> None:
        """Write the magic and the header."""
        from mcap.records import Header
        self._stream.write(_MAGIC)
        self._put(Header(profile, library))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a schema (to the open chunk and the summary); return its id."""
        from mcap.records import Schema
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._chunk_extra += self._put(schema, chunk=True)
        self._maybe_close_chunk()
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Optional[Dict[str, str]] = None) -> int:
        """Add a channel (to the open chunk and the summary); return its id."""
        from mcap.records import Channel
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata or {}))
        self._channels.append(channel)
        self._chunk_extra += self._put(channel, chunk=True)
        self._maybe_close_chunk()
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: Union[bytes, memoryview],
                    publish_time: int, sequence: int = 0) -> None:
        """Append a message record to the open chunk; close the chunk once it is full."""
        chunk = self._chunk
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = []
        index += (log_time, len(chunk))
        chunk += _MESSAGE.pack(0x05, 22 + len(data), channel_id, sequence, log_time,
                               publish_time)
        chunk += data
        if len(chunk) > self._chunk_size:
            self._close_chunk()

    def _maybe_close_chunk(self):
        if len(self._chunk) > self._chunk_size:
            self._close_chunk()

    def _close_chunk(self):
        """Write the open chunk (if it has a message), its message indexes; index it."""
        from mcap.records import Chunk, ChunkIndex
        if not self._index:
            return
        data = bytes(self._chunk)
        start = min(min(index[0::2]) for index in self._index.values())
        end = max(max(index[0::2]) for index in self._index.values())
        compressed = self._compress(data)
        offset = self._stream.tell()
        length = self._put(Chunk(
            compression=self._compression, data=compressed, message_start_time=start,
            message_end_time=end, uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data)))
        offsets, position = {}, offset + length
        for channel_id, index in self._index.items():
            offsets[channel_id] = position
            count = len(index) // 2
            self._counts[channel_id] = self._counts.get(channel_id, 0) + count
            self._closed_count += count
            record = struct.pack(f'<BQHI{len(index)}Q', 0x07, 6 + 8 * len(index), channel_id,
                                 8 * len(index), *index)
            self._stream.write(record)
            position += len(record)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=offset,
            chunk_length=length, message_index_offsets=offsets,
            message_index_length=position - offset - length, compression=self._compression,
            compressed_size=len(compressed), uncompressed_size=len(data)))
        self._times += (start, end)
        self._chunk = bytearray()
        self._index = {}
        self._chunk_extra = 0

    @property
    def size(self) -> int:
        """Bytes of the file so far, counting the open chunk's message records uncompressed."""
        return self._stream.tell() + len(self._chunk) - self._chunk_extra

    def add_metadata(self, name: str, data: Dict[str, str]) -> None:
        """Write a metadata record (outside chunks) and index it."""
        from mcap.records import Metadata, MetadataIndex
        offset = self._stream.tell()
        length = self._put(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def flush(self) -> None:
        """Write the open chunk, if it has a message, and flush the stream."""
        self._close_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Write the last chunk, data end, the summary, the footer and the magic."""
        from mcap.data_stream import RecordBuilder
        from mcap.opcode import Opcode
        from mcap.records import DataEnd, Footer, Statistics, SummaryOffset
        self._close_chunk()
        self._put(DataEnd(0))
        summary_start = self._stream.tell()
        builder = RecordBuilder()
        statistics = Statistics(
            attachment_count=0, channel_count=len(self._channels),
            channel_message_counts=self._counts, chunk_count=len(self._chunk_indexes),
            message_count=self._closed_count, metadata_count=len(self._metadata_indexes),
            message_start_time=min(self._times[0::2], default=0),
            message_end_time=max(self._times[1::2], default=0),
            schema_count=len(self._schemas))
        offsets = []
        for opcode, records in ((Opcode.SCHEMA, self._schemas),
                                (Opcode.CHANNEL, self._channels),
                                (Opcode.STATISTICS, [statistics]),
                                (Opcode.CHUNK_INDEX, self._chunk_indexes),
                                (Opcode.ATTACHMENT_INDEX, []),
                                (Opcode.METADATA_INDEX, self._metadata_indexes)):
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + group_start,
                                         group_length=builder.count - group_start))
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start,
                                     summary_offset_start), zlib.crc32(summary))
        self._stream.write(summary)
        self._put(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                         summary_crc=crc))
        self._stream.write(_MAGIC)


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
        self._mcap = (chunk_size, compression)
        self.topics: Dict[str, TopicInfo] = {}
        self._channels: Dict[str, int] = {}
        self._schemas: Dict[str, Any] = {}
        self._sequence: Dict[str, int] = {}
        self.files: List[Dict[str, Any]] = []   # per file: path, start, end, count
        self.closed = False
        self.info: Optional[Dict[str, Any]] = None
        self._open_file(self.mcap_path)

    def _open_file(self, mcap_path):
        """Start ``mcap_path`` (a new file of the bag) with every schema and channel so far."""
        chunk_size, compression = self._mcap
        try:
            self._stream = open(mcap_path, 'xb')
        except OSError as err:
            raise type(err)(f'cannot write {mcap_path}: {err.strerror or err}') from None
        self.mcap_path = mcap_path
        self._writer = McapStream(self._stream, chunk_size, compression)
        self._writer.start(profile='ros2', library=_library_name())
        self.files.append({'path': mcap_path.name, 'start': None, 'end': None, 'count': 0})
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

    def _should_split(self, log_time_ns):
        current = self.files[-1]
        if not current['count']:
            return False
        if self._max_duration_ns and log_time_ns - current['start'] >= self._max_duration_ns:
            return True
        return bool(self._max_size) and self._writer.size >= self._max_size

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
    def start_ns(self) -> Optional[int]:
        """Return the earliest log time written, None before the first message."""
        return min((f['start'] for f in self.files if f['count']), default=None)

    @property
    def end_ns(self) -> Optional[int]:
        """Return the latest log time written, None before the first message."""
        return max((f['end'] for f in self.files if f['count']), default=None)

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
        if type(data) is not bytes:   # e.g. a memoryview of doubles: its bytes, not items
            data = bytes(data)
        self._writer.add_message(
            channel, log_time_ns, data,
            log_time_ns if publish_time_ns is None else int(publish_time_ns),
            sequence & 0xFFFFFFFF)
        current = self.files[-1]
        if current['count']:
            if log_time_ns < current['start']:
                current['start'] = log_time_ns
            elif log_time_ns > current['end']:
                current['end'] = log_time_ns
        else:
            current['start'] = current['end'] = log_time_ns
        current['count'] += 1
        self.topics[topic].message_count += 1

    def flush(self) -> None:
        """End the chunk in progress and push it to the file, so a crash cannot lose it."""
        self._check_open()
        self._writer.flush()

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
