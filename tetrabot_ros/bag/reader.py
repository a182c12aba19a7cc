"""
Read ROS 2 MCAP bags: ours and those of ``ros2 bag record -s mcap``, whole or broken.

A bag is a directory with ``metadata.yaml`` (its ``relative_file_paths`` name the
MCAP files; rosbag2 before Humble wrote them relative to the parent directory),
a directory of ``.mcap`` files, or one ``.mcap`` file. Chunks may be
uncompressed, zstd or lz4; a bag written with rosbag2's file compression
(``NAME_0.mcap.zstd``) is decompressed in memory.

Messages are read by a linear scan of the records (mcap.dev spec: magic, then
``opcode:u8 length:u64 body``), so a file that was never closed or is cut short
plays up to the last whole chunk; a record that claims more bytes than remain, a
chunk that fails to decompress or its CRC, and a missing footer are reported as a
:class:`BagProblem` with the byte offset and skipped. Messages come out in log
time order within a chunk and across chunks whose start times do not go back
(as every sequential writer produces).
"""

from __future__ import annotations

import heapq
import io
import os
from pathlib import Path
import struct
from typing import Any, Dict, Iterable, Iterator, List, NamedTuple, Optional, Union
import zlib

from tetrabot_ros.bag import BagExtraMissing, require_extra
from tetrabot_ros.bag.metadata import METADATA_FILE, parse_info, read_metadata_yaml
from tetrabot_ros.bag.metadata import topic_qos_from_info
from tetrabot_ros.bag.msgdefs import normalize_type
from tetrabot_ros.bag.qos import load_profiles
from tetrabot_ros.bag.writer import TopicInfo

MAGIC = b'\x89MCAP0\r\n'
_ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'
_MESSAGE_FIELDS = struct.Struct('<HIQQ')   # channel, sequence, log time, publish time
_OPCODES = {0x01: 'header', 0x02: 'footer', 0x03: 'schema', 0x04: 'channel', 0x05: 'message',
            0x06: 'chunk', 0x07: 'message index', 0x08: 'chunk index', 0x09: 'attachment',
            0x0A: 'attachment index', 0x0B: 'statistics', 0x0C: 'metadata',
            0x0D: 'metadata index', 0x0E: 'summary offset', 0x0F: 'data end'}


class BagMessage(NamedTuple):
    """One recorded message: the serialized (CDR) bytes, receive and publish times in ns."""

    topic: str
    msg_type: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int   # the publisher's source timestamp, as rosbag2 records it


class BagProblem(NamedTuple):
    """Something wrong in a bag file, at a byte offset; what is around it still plays."""

    path: str
    offset: int
    message: str

    def __str__(self) -> str:
        """Return ``file: at byte N: what``."""
        return f'{self.path}: at byte {self.offset}: {self.message}'


class _Summary:
    """What the reader learnt about one file: channels, schemas, counts, times."""

    def __init__(self):
        self.schemas = {}
        self.channels = {}
        self.counts = {}
        self.start = None
        self.end = None
        self.info = None
        self.complete = False

    def count(self, channel_id, log_time):
        self.counts[channel_id] = self.counts.get(channel_id, 0) + 1
        self.start = log_time if self.start is None else min(self.start, log_time)
        self.end = log_time if self.end is None else max(self.end, log_time)


def _decompress(compression, data, size):
    if compression == '':
        return data
    if compression == 'zstd':
        require_extra('zstandard')
        import zstandard
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        require_extra('lz4')
        import lz4.frame
        return lz4.frame.decompress(data)
    raise ValueError(f'unsupported chunk compression {compression!r}')


def _records(buffer, report, where):
    """Yield ``(position, opcode, body)`` of the records in ``buffer``; stop at a short one."""
    pos, size = 0, len(buffer)
    while pos < size:
        if size - pos < 9:
            report(f'{where} (+{pos}): record header cut short')
            return
        opcode, length = struct.unpack_from('<BQ', buffer, pos)
        if length > size - pos - 9:
            report(f'{where} (+{pos}): {_OPCODES.get(opcode, "unknown")} record claims '
                   f'{length} bytes, {size - pos - 9} remain')
            return
        yield pos, opcode, memoryview(buffer)[pos + 9:pos + 9 + length]
        pos += 9 + length


class BagReader:
    """
    An opened bag; iterate it (again and again) for :class:`BagMessage` tuples.

    ``topics`` maps each topic to a TopicInfo (type, QoS profiles, type hash,
    definition, message count); ``start_time_ns``/``end_time_ns`` bound the log
    times; ``metadata`` is the rosbag2 info mapping (from metadata.yaml or the
    files' ``rosbag2`` record) or None; ``problems`` lists what was found broken.
    Reading the summary of an intact file is quick; a broken file is scanned once
    to learn its topics.
    """

    def __init__(self, path: Union[str, os.PathLike[str]]) -> None:
        """Open the bag at ``path``; raise ValueError if it holds no MCAP file."""
        require_extra('mcap')
        self.path = Path(path)
        self.problems: List[BagProblem] = []
        self.metadata: Optional[Dict[str, Any]] = None
        self.files = [f for f in self._resolve(self.path) if self._is_mcap(f)]
        if not self.files:
            raise ValueError(f'{self.path} is not a bag: '
                             + '; '.join(f'{p.path}: {p.message}' for p in self.problems))
        self._summaries = None

    # -- locating the files -------------------------------------------------------------

    def _resolve(self, path):
        if not path.exists():
            raise FileNotFoundError(f'no bag at {path}')
        if path.is_file():
            if path.name == METADATA_FILE:
                return self._resolve(path.parent)
            return [path]
        meta = path / METADATA_FILE
        if meta.is_file():
            self.metadata = read_metadata_yaml(meta)
            storage = self.metadata.get('storage_identifier', '')
            if storage != 'mcap':
                raise ValueError(f'{meta}: storage {storage!r} is not supported (only mcap)')
            files = []
            for rel in self.metadata.get('relative_file_paths') or []:
                for candidate in (path / rel, path.parent / rel, path / Path(rel).name):
                    if candidate.is_file():
                        files.append(candidate)
                        break
                else:
                    self._problem(path / rel, 0, 'listed in metadata.yaml but missing')
            if files or self.metadata.get('relative_file_paths'):
                return files
        files = sorted(path.glob('*.mcap')) + sorted(path.glob('*.mcap.zstd'))
        if not files:
            raise ValueError(f'{path}: no metadata.yaml and no .mcap files')
        return files

    def _is_mcap(self, path):
        """Whether ``path`` starts as an MCAP file (or a zstd frame); else say why."""
        expected, what = (_ZSTD_MAGIC, 'zstd-compressed') if path.name.endswith('.zstd') else (
            MAGIC, 'an MCAP file')
        try:
            with open(path, 'rb') as stream:
                head = stream.read(len(expected))
        except OSError as err:
            self._problem(path, 0, f'cannot open: {err.strerror or err}')
            return False
        if head != expected:
            self._problem(path, 0, 'empty file' if not head else f'not {what} (bad magic)')
        return head == expected

    def _problem(self, path, offset, message):
        problem = BagProblem(str(path), offset, message)
        if problem not in self.problems:
            self.problems.append(problem)

    @staticmethod
    def _open(path):
        if path.name.endswith('.zstd'):
            require_extra('zstandard')
            import zstandard
            with open(path, 'rb') as raw:
                return io.BytesIO(zstandard.ZstdDecompressor().stream_reader(raw).read())
        return open(path, 'rb')

    # -- summary ----------------------------------------------------------------------

    def _summary_fast(self, path):
        """Summary section of an intact file via the mcap library, or None."""
        from mcap.exceptions import McapError
        from mcap.reader import SeekingReader

        try:
            with self._open(path) as stream:
                reader = SeekingReader(stream)
                summary = reader.get_summary()
                if summary is None or summary.statistics is None:
                    return None
                result = _Summary()
                result.schemas = dict(summary.schemas)
                result.channels = dict(summary.channels)
                stats = summary.statistics
                result.counts = dict(stats.channel_message_counts)
                if stats.message_count:
                    result.start, result.end = stats.message_start_time, stats.message_end_time
                for record in reader.iter_metadata():
                    if record.name == 'rosbag2' and 'serialized_metadata' in record.metadata:
                        result.info = parse_info(record.metadata['serialized_metadata'])
                result.complete = True
                return result
        except BagExtraMissing:
            raise
        except (McapError, OSError, ValueError, struct.error, EOFError, KeyError):
            return None

    def _summaries_of_files(self):
        if self._summaries is None:
            summaries = []
            for path in self.files:
                summary = self._summary_fast(path)
                if summary is None:
                    summary = _Summary()
                    for _ in self._scan(path, summary, None, count=True):
                        pass
                summaries.append(summary)
            self._summaries = summaries
        return self._summaries

    @property
    def topics(self) -> Dict[str, TopicInfo]:
        """``{topic: TopicInfo}`` over all files, with message counts."""
        qos_from_yaml = topic_qos_from_info(self.metadata) if self.metadata else {}
        hashes = {}
        for entry in (self.metadata or {}).get('topics_with_message_count') or []:
            meta = entry.get('topic_metadata') or {}
            if meta.get('name'):
                hashes[meta['name']] = meta.get('type_description_hash') or ''
        topics: Dict[str, TopicInfo] = {}
        for summary in self._summaries_of_files():
            if summary.info and not qos_from_yaml:
                qos_from_yaml = topic_qos_from_info(summary.info)
            for channel_id, channel in summary.channels.items():
                info = topics.get(channel.topic)
                if info is None:
                    info = self._topic_info(channel, summary.schemas.get(channel.schema_id),
                                            qos_from_yaml, hashes)
                    topics[channel.topic] = info
                info.message_count += summary.counts.get(channel_id, 0)
        return topics

    def _topic_info(self, channel, schema, qos_from_yaml, hashes):
        type_name, definition, encoding = '', '', ''
        if schema is not None:
            type_name = schema.name
            definition = bytes(schema.data).decode('utf-8', errors='replace')
            encoding = schema.encoding
            try:
                type_name = normalize_type(type_name)
            except ValueError:
                pass
        try:
            profiles = load_profiles(channel.metadata.get('offered_qos_profiles'))
        except ValueError as err:
            self._problem(self.path, 0, f'topic {channel.topic}: {err}')
            profiles = []
        if not profiles:
            profiles = qos_from_yaml.get(channel.topic, [])
        type_hash = channel.metadata.get('topic_type_hash') or hashes.get(channel.topic, '')
        return TopicInfo(channel.topic, type_name, channel.message_encoding, profiles,
                         type_hash, definition, encoding)

    @property
    def start_time_ns(self) -> Optional[int]:
        """Earliest log time in the bag (None if it has no messages)."""
        starts = [s.start for s in self._summaries_of_files() if s.start is not None]
        return min(starts) if starts else None

    @property
    def end_time_ns(self) -> Optional[int]:
        """Latest log time in the bag (None if it has no messages)."""
        ends = [s.end for s in self._summaries_of_files() if s.end is not None]
        return max(ends) if ends else None

    @property
    def message_count(self) -> int:
        """Return the number of messages that can be read."""
        return sum(t.message_count for t in self.topics.values())

    # -- messages ---------------------------------------------------------------------

    def messages(self, topics: Optional[Iterable[str]] = None,
                 start_time_ns: Optional[int] = None) -> Iterator[BagMessage]:
        """Yield BagMessage in log time order, of ``topics`` only, from ``start_time_ns`` on."""
        wanted = None if topics is None else set(topics)
        summaries = self._summaries_of_files()
        for path, summary in zip(self.files, summaries):
            for message in self._scan(path, summary, wanted):
                if start_time_ns is None or message.log_time_ns >= start_time_ns:
                    yield message

    def __iter__(self) -> Iterator[BagMessage]:
        """Iterate all messages, see :meth:`messages`."""
        return self.messages()

    def _scan(self, path, summary, wanted, count=False):
        """Linear scan of one file; fills ``summary`` when ``count``, yields BagMessage."""
        from mcap.data_stream import ReadDataStream
        from mcap.records import Channel, Chunk, Metadata, Schema

        channels = dict(summary.channels)
        schemas = dict(summary.schemas)
        topics = {}   # channel id: (topic, type name), while no schema or channel comes
        heap = []

        def parse(cls, body, *length):
            return cls.read(ReadDataStream(io.BytesIO(bytes(body))), *length)

        def topic_and_type(channel_id):
            channel = channels.get(channel_id)
            if channel is None:
                raise ValueError(f'unknown channel {channel_id}')
            schema = schemas.get(channel.schema_id)
            type_name = schema.name if schema is not None else ''
            try:
                type_name = normalize_type(type_name)
            except ValueError:
                pass
            return channel.topic, type_name

        def handle(opcode, body):
            """Process a schema, channel or message record; return a BagMessage or None."""
            if opcode == 0x05:
                if len(body) < 22:
                    raise ValueError('shorter than its fixed fields')
                channel_id, _, log_time, publish_time = _MESSAGE_FIELDS.unpack_from(body)
                named = topics.get(channel_id)
                if named is None:
                    named = topics[channel_id] = topic_and_type(channel_id)
                if count:
                    summary.count(channel_id, log_time)
                if wanted is not None and named[0] not in wanted:
                    return None
                return BagMessage(named[0], named[1], bytes(body[22:]), log_time, publish_time)
            if opcode == 0x03:
                schema = parse(Schema, body)
                schemas[schema.id] = summary.schemas[schema.id] = schema
                topics.clear()
            elif opcode == 0x04:
                channel = parse(Channel, body)
                channels[channel.id] = summary.channels[channel.id] = channel
                topics.clear()
            elif opcode == 0x0C and count:
                record = parse(Metadata, body)
                if record.name == 'rosbag2' and 'serialized_metadata' in record.metadata:
                    summary.info = parse_info(record.metadata['serialized_metadata'])
            return None

        def safe(offset, opcode, body, where):
            try:
                return handle(opcode, body)
            except Exception as err:  # a damaged record: report it, read on
                self._problem(path, offset, f'{where}: damaged '
                              f'{_OPCODES.get(opcode, "unknown")} record ({err})')
                return None

        def flush(until=None):
            while heap and (until is None or heap[0][0] <= until):
                yield heapq.heappop(heap)[2]

        try:
            stream = self._open(path)
        except BagExtraMissing:
            raise
        except OSError as err:
            self._problem(path, 0, f'cannot open: {err}')
            return
        with stream:
            size = stream.seek(0, io.SEEK_END)
            stream.seek(0)
            if stream.read(8) != MAGIC:
                self._problem(path, 0, 'not an MCAP file (bad magic)')
                return
            offset, serial = 8, 0
            while True:
                if offset >= size:
                    self._problem(path, offset, 'no footer: the file ends early (the '
                                  'recording was not closed); messages before are kept')
                    break
                head = stream.read(9)
                if len(head) < 9:
                    self._problem(path, offset, 'record header cut short: the file is '
                                  'truncated; messages before are kept')
                    break
                opcode, length = struct.unpack('<BQ', head)
                if length > size - offset - 9:
                    self._problem(path, offset, f'{_OPCODES.get(opcode, "unknown")} record '
                                  f'claims {length} bytes, {size - offset - 9} remain: the file '
                                  'is truncated or corrupt; messages before are kept')
                    break
                body = stream.read(length)
                if opcode == 0x02:
                    break
                if opcode == 0x06:
                    start, messages = self._read_chunk(path, offset, body, parse, Chunk, safe)
                    if start is not None:
                        yield from flush(start)
                    for message in messages:
                        heapq.heappush(heap, (message.log_time_ns, serial, message))
                        serial += 1
                else:
                    message = safe(offset, opcode, body, 'data section')
                    if message is not None:
                        yield from flush(message.log_time_ns)
                        yield message
                offset += 9 + length
        yield from flush()

    def _read_chunk(self, path, offset, body, parse, chunk_cls, safe):
        """Return the chunk's start time and its messages (the caller orders them)."""
        where = f'chunk at byte {offset}'
        try:
            chunk = parse(chunk_cls, body)
            data = _decompress(chunk.compression, chunk.data, chunk.uncompressed_size)
        except BagExtraMissing:
            raise
        except Exception as err:
            self._problem(path, offset, f'{where} cannot be read ({err}); its messages are lost')
            return None, []
        if len(data) != chunk.uncompressed_size:
            self._problem(path, offset, f'{where} holds {len(data)} bytes, not '
                          f'{chunk.uncompressed_size}; its messages are lost')
            return None, []
        if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            self._problem(path, offset, f'{where}: CRC mismatch; its messages are lost')
            return None, []
        messages = []
        for pos, opcode, inner in _records(
                data, lambda text: self._problem(path, offset, text), where):
            message = safe(offset, opcode, inner, f'{where} (+{pos})')
            if message is not None:
                messages.append(message)
        return chunk.message_start_time, messages


def open_bag(path: Union[str, os.PathLike[str]]) -> BagReader:
    """Open a bag directory or ``.mcap`` file for reading; see :class:`BagReader`."""
    return BagReader(path)
