"""
Bag core without ROS: definitions, QoS, writing, reading (also broken files), timing.

Messages are serialized with rosbags' CDR serializer and their definitions made
by rosbags, so the writer is checked against code that is not ours; rosbags and
mcap-ros2-support then read and decode every message back.
"""

import math
import os
from pathlib import Path
import shutil
import struct

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from tetrabot_ros.bag import (BagWriter, DefinitionNotFound, message_definition, open_bag,
                              qos_profile, ReplayScheduler)
from tetrabot_ros.bag.msgdefs import msg_dependencies, SEPARATOR, split_definition
from tetrabot_ros.bag.qos import (adapt_offer_to_recorded_offers, adapt_request_to_offers,
                                  dump_profiles, INFINITE_NS, load_profiles, normalize_profile)
from tetrabot_ros.bag.schedule import format_progress, paced, parse_remaps
import yaml

TS = get_typestore(Stores.ROS2_JAZZY)
STRING = 'std_msgs/msg/String'
JOINTS = 'sensor_msgs/msg/JointState'
T0 = 1_714_557_600_000_000_000


def cdr(msgtype, **fields):
    """Serialize a message with rosbags (not our code)."""
    return bytes(TS.serialize_cdr(TS.types[msgtype](**fields), msgtype))


def joint_state(k):
    """Serialize a JointState whose values depend on ``k``."""
    header = TS.types['std_msgs/msg/Header'](
        stamp=TS.types['builtin_interfaces/msg/Time'](sec=k, nanosec=k * 1000),
        frame_id='base')
    return cdr(JOINTS, header=header, name=['limb1', 'limb2'],
               position=np.array([0.1 * k, -0.2 * k]), velocity=np.array([], dtype=np.float64),
               effort=np.array([], dtype=np.float64))


def definition(msgtype):
    """Return the ros2msg definition text rosbags generates."""
    return TS.generate_msgdef(msgtype, ros_version=2)[0]


def write_sample_bag(path, compression='zstd', n=20, flush_every=None):
    """Two topics, ``n`` messages each, 10 ms apart; return [(topic, data, t)] in order."""
    written = []
    with BagWriter(path, compression=compression) as bag:
        bag.add_topic('/chatter', STRING, qos_profiles=[qos_profile()],
                      definition=definition(STRING), type_hash=TS.hash_rihs01(STRING))
        bag.add_topic('/joints', JOINTS, qos_profiles=[qos_profile(reliability='best_effort')],
                      definition=definition(JOINTS), type_hash='')
        for k in range(n):
            for topic, data in (('/chatter', cdr(STRING, data=f'hello {k}')),
                                ('/joints', joint_state(k))):
                t = T0 + k * 10_000_000 + (topic == '/joints') * 1000
                bag.write(topic, data, t, publish_time_ns=t - 500)
                written.append((topic, data, t))
            if flush_every and k % flush_every == flush_every - 1:
                bag.flush()
    return written


# -- message definitions -------------------------------------------------------------------

def make_share(root, files):
    """Install ``{'pkg/msg/Type.msg': text}`` under ``root/share``; return the prefix."""
    for rel, text in files.items():
        path = root / 'share' / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_definition_text_is_rosbag2s_layout(tmp_path):
    prefix = make_share(tmp_path, {
        'robot_msgs/msg/Limb.msg': '# a limb\nstd_msgs/Header header\nPressure[3] muscles\n'
                                   'uint8 MODE_A=1\nstring<=8 name\n',
        'robot_msgs/msg/Pressure.msg': 'float64 pascal\nbuiltin_interfaces/Time stamp\n',
        'std_msgs/msg/Header.msg': 'builtin_interfaces/Time stamp\nstring frame_id\n',
        'builtin_interfaces/msg/Time.msg': 'int32 sec\nuint32 nanosec\n',
    })
    encoding, text = message_definition('robot_msgs/msg/Limb', search_paths=[prefix])
    assert encoding == 'ros2msg'
    # Own text first; dependencies sorted and depth first, each once (Time only once).
    expected = ('# a limb\nstd_msgs/Header header\nPressure[3] muscles\nuint8 MODE_A=1\n'
                'string<=8 name\n'
                f'\n{SEPARATOR}\nMSG: robot_msgs/Pressure\n'
                'float64 pascal\nbuiltin_interfaces/Time stamp\n'
                f'\n{SEPARATOR}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n'
                f'\n{SEPARATOR}\nMSG: std_msgs/Header\n'
                'builtin_interfaces/Time stamp\nstring frame_id\n')
    assert text == expected
    names = [name for name, _ in split_definition(text)]
    assert names == ['', 'robot_msgs/Pressure', 'builtin_interfaces/Time', 'std_msgs/Header']
    # pkg/Type names the same type.
    assert message_definition('robot_msgs/Limb', search_paths=[prefix]) == (encoding, text)


def test_definition_falls_back_to_idl_and_reports_missing(tmp_path):
    prefix = make_share(tmp_path, {
        'idl_msgs/msg/Only.idl': '#include "idl_msgs/msg/Dep.idl"\nmodule idl_msgs {};\n',
        'idl_msgs/msg/Dep.idl': 'module idl_msgs { module msg { struct Dep { long x; }; }; };\n',
        'bad_msgs/msg/Uses.msg': 'missing_msgs/Gone g\n',
    })
    encoding, text = message_definition('idl_msgs/msg/Only', search_paths=[prefix])
    assert encoding == 'ros2idl'
    assert text.startswith(f'{SEPARATOR}\nIDL: idl_msgs/msg/Only\n#include')
    assert f'\n{SEPARATOR}\nIDL: idl_msgs/msg/Dep\nmodule idl_msgs' in text
    with pytest.raises(DefinitionNotFound, match='missing_msgs/Gone'):
        message_definition('bad_msgs/msg/Uses', search_paths=[prefix])
    with pytest.raises(DefinitionNotFound):
        message_definition('nope_msgs/msg/Nothing', search_paths=[prefix])


def test_msg_dependencies_parse_fields_not_comments_or_constants():
    text = ('# Header in a comment\n  geometry_msgs/Point[] pts  # trailing\nPoint p\n'
            'int32 X=3\nstring<=5 s\nwstring w\nfloat64[<=4] f\n\nbyte[16] raw\n')
    assert msg_dependencies(text, 'geometry_msgs') == ['geometry_msgs/Point']


# -- QoS -------------------------------------------------------------------------------

def test_qos_profiles_round_trip_and_read_version_8_integers():
    offered = qos_profile(history='unknown', depth=0, reliability='best_effort',
                          deadline_ns=INFINITE_NS, liveliness='automatic')
    text = dump_profiles([offered])
    assert text.startswith('- history: unknown\n  depth: 0\n  reliability: best_effort\n')
    assert load_profiles(text) == [offered]
    assert load_profiles('') == [] and load_profiles(None) == []
    # rosbag2 <= v8 wrote rmw enum integers; Foxy's Fast DDS wrote 2^31-1 s as "infinite".
    v8 = yaml.safe_dump([{'history': 1, 'depth': 5, 'reliability': 2, 'durability': 1,
                          'deadline': {'sec': 2147483647, 'nsec': 4294967295},
                          'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 1,
                          'liveliness_lease_duration': {'sec': 1, 'nsec': 5},
                          'avoid_ros_namespace_conventions': False}])
    (profile,) = load_profiles(v8)
    assert (profile['history'], profile['reliability'], profile['durability'],
            profile['liveliness']) == ('keep_last', 'best_effort', 'transient_local',
                                       'automatic')
    assert profile['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert profile['liveliness_lease_duration'] == {'sec': 1, 'nsec': 5}
    with pytest.raises(ValueError, match='reliability'):
        normalize_profile({'reliability': 'sometimes'})


def test_qos_adaptation_follows_rosbag2():
    reliable = qos_profile()
    best_effort = qos_profile(reliability='best_effort')
    latched = qos_profile(durability='transient_local')
    assert adapt_request_to_offers([reliable, reliable])['reliability'] == 'reliable'
    assert adapt_request_to_offers([reliable, best_effort])['reliability'] == 'best_effort'
    assert adapt_request_to_offers([latched])['durability'] == 'transient_local'
    assert adapt_request_to_offers([latched, reliable])['durability'] == 'volatile'
    offer, mixed = adapt_offer_to_recorded_offers(
        [qos_profile(history='unknown', depth=0, reliability='best_effort')] * 2)
    assert not mixed and offer['reliability'] == 'best_effort'
    assert (offer['history'], offer['depth']) == ('keep_last', 10)
    offer, mixed = adapt_offer_to_recorded_offers([reliable, best_effort])
    assert mixed and offer == qos_profile()
    assert adapt_offer_to_recorded_offers([]) == (qos_profile(), False)


# -- writing, and reading back with independent readers -------------------------------------

@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_written_bag_is_read_by_rosbags_and_mcap_ros2(tmp_path, compression):
    bag_dir = tmp_path / 'run1'
    written = write_sample_bag(bag_dir, compression, n=20)
    mcap_path = bag_dir / 'run1_0.mcap'
    assert sorted(p.name for p in bag_dir.iterdir()) == ['metadata.yaml', 'run1_0.mcap']

    with open(mcap_path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            STRING: 'ros2msg', JOINTS: 'ros2msg'}
        channels = {c.topic: c for c in summary.channels.values()}
        assert {c.message_encoding for c in channels.values()} == {'cdr'}
        assert set(channels['/joints'].metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert load_profiles(channels['/joints'].metadata['offered_qos_profiles'])[0][
            'reliability'] == 'best_effort'
        # rosbags' AnyReader below checks this hash against the definition.
        assert channels['/chatter'].metadata['topic_type_hash'] == TS.hash_rihs01(STRING)
        chunk_compressions = {c.compression for c in summary.chunk_indexes}
        assert chunk_compressions == {'' if compression == 'none' else compression}
        decoded = [(c.topic, m.log_time, m.publish_time, d)
                   for _, c, m, d in reader.iter_decoded_messages(log_time_order=True)]
        (record,) = [r for r in reader.iter_metadata() if r.name == 'rosbag2']
    assert [(t, time) for t, time, _, _ in decoded] == [(t, time) for t, _, time in written]
    assert all(pub == log - 500 for _, log, pub, _ in decoded)
    texts = [d.data for t, _, _, d in decoded if t == '/chatter']
    assert texts == [f'hello {k}' for k in range(20)]
    positions = [list(d.position) for t, _, _, d in decoded if t == '/joints']
    assert positions == [pytest.approx([0.1 * k, -0.2 * k]) for k in range(20)]

    with AnyReader([bag_dir], default_typestore=TS) as reader:
        got = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
        assert {c.topic: c.msgtype for c in reader.connections} == {
            '/chatter': STRING, '/joints': JOINTS}
        names = [reader.deserialize(raw, JOINTS).header.frame_id
                 for c, _, raw in reader.messages() if c.topic == '/joints']
    assert got == [(topic, t, data) for topic, data, t in written]
    assert names == ['base'] * 20

    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta == yaml.safe_load(record.metadata['serialized_metadata'])
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == ['run1_0.mcap']
    assert meta['message_count'] == 40
    assert meta['starting_time'] == {'nanoseconds_since_epoch': T0}
    assert meta['duration'] == {'nanoseconds': 19 * 10_000_000 + 1000}
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert topics['/joints']['message_count'] == 20
    assert topics['/joints']['topic_metadata']['type'] == JOINTS
    assert topics['/joints']['topic_metadata']['offered_qos_profiles'][0]['reliability'] == \
        'best_effort'
    assert meta['files'][0]['message_count'] == 40 and meta['ros_distro']


def test_open_bag_reads_directory_file_and_topics(tmp_path):
    written = write_sample_bag(tmp_path / 'b', n=5)
    for path in (tmp_path / 'b', tmp_path / 'b' / 'b_0.mcap', tmp_path / 'b' / 'metadata.yaml'):
        reader = open_bag(path)
        assert [(m.topic, m.data, m.log_time_ns) for m in reader] == written
        assert reader.problems == []
    assert reader.start_time_ns == T0 and reader.end_time_ns == written[-1][2]
    info = reader.topics['/joints']
    assert (info.msg_type, info.message_count, info.serialization_format) == (JOINTS, 5, 'cdr')
    assert info.qos_profiles[0]['reliability'] == 'best_effort'
    assert info.definition == definition(JOINTS)
    topic, msg_type, data, log_time, publish_time = next(iter(reader.messages(
        topics=['/joints'])))
    assert (topic, msg_type, data, log_time, publish_time) == (
        '/joints', JOINTS, written[1][1], written[1][2], written[1][2] - 500)
    assert [m.log_time_ns for m in reader.messages(start_time_ns=T0 + 30_000_000)] == [
        t for _, _, t in written if t >= T0 + 30_000_000]


def test_bare_mcap_output_and_writer_errors(tmp_path):
    path = tmp_path / 'alone.mcap'
    with BagWriter(path) as bag:
        bag.add_topic('/chatter', STRING, definition=definition(STRING))
        bag.write('/chatter', cdr(STRING, data='x'), T0)
        with pytest.raises(KeyError, match='/nope'):
            bag.write('/nope', b'', T0)
        with pytest.raises(ValueError, match='already'):
            bag.add_topic('/chatter', STRING, definition='')
    assert list(tmp_path.iterdir()) == [path]
    reader = open_bag(path)
    assert [m.data for m in reader] == [cdr(STRING, data='x')]
    assert reader.topics['/chatter'].qos_profiles == []
    with pytest.raises(FileExistsError):
        BagWriter(path)
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('')
    with pytest.raises(FileExistsError, match='not empty'):
        BagWriter(tmp_path / 'full')
    with pytest.raises(ValueError, match='compression'):
        BagWriter(tmp_path / 'c', compression='gzip')


def test_topic_without_definition_is_stored_as_rosbag2_does(tmp_path):
    with BagWriter(tmp_path / 'u') as bag:
        bag.add_topic('/odd', 'odd_msgs/msg/Thing', definition='')
        bag.write('/odd', b'\x00\x01\x00\x00', T0)
    info = open_bag(tmp_path / 'u').topics['/odd']
    assert (info.msg_type, info.definition, info.definition_encoding) == (
        'odd_msgs/msg/Thing', '', 'unknown')


def test_messages_come_out_in_log_time_order(tmp_path):
    # Receive order is not log time order across topics: within a chunk they are sorted,
    # and across chunks that start later.
    times = [T0 + t for t in (30, 10, 20, 50, 40)]
    with BagWriter(tmp_path / 'o') as bag:
        bag.add_topic('/chatter', STRING, definition=definition(STRING))
        for k, t in enumerate(times):
            bag.write('/chatter', cdr(STRING, data=str(k)), t)
            if k == 2:
                bag.flush()
    assert [m.log_time_ns - T0 for m in open_bag(tmp_path / 'o')] == [10, 20, 30, 40, 50]


# -- broken files ----------------------------------------------------------------------------

def chunk_offsets(path):
    """Byte offsets and lengths of the chunk records of a closed file."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    return [(c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes]


def test_truncated_file_plays_whole_chunks_and_says_where(tmp_path):
    written = write_sample_bag(tmp_path / 'full', n=12, flush_every=3)  # 4 chunks of 6
    source = tmp_path / 'full' / 'full_0.mcap'
    chunks = chunk_offsets(source)
    assert len(chunks) == 4
    data = source.read_bytes()
    for cut_chunk in range(4):
        start, length = chunks[cut_chunk]
        cut = start + length // 2
        broken = tmp_path / f'cut{cut_chunk}.mcap'
        broken.write_bytes(data[:cut])
        reader = open_bag(broken)
        got = [(m.topic, m.data, m.log_time_ns) for m in reader]
        assert got == written[:6 * cut_chunk]
        assert reader.message_count == 6 * cut_chunk
        (problem,) = reader.problems
        assert problem.offset == start and 'truncated' in problem.message
        assert f'at byte {start}' in str(problem)
    # Cut inside the summary: every message is there, the problem is past the data.
    (last_start, last_length) = chunks[-1]
    broken = tmp_path / 'summary_cut.mcap'
    broken.write_bytes(data[:-30])
    reader = open_bag(broken)
    assert [m.data for m in reader] == [d for _, d, _ in written]
    assert reader.problems and all(p.offset > last_start + last_length for p in reader.problems)


def test_unclosed_recording_keeps_flushed_chunks(tmp_path):
    bag = BagWriter(tmp_path / 'crash', compression='zstd')
    bag.add_topic('/chatter', STRING, definition=definition(STRING))
    for k in range(10):
        bag.write('/chatter', cdr(STRING, data=str(k)), T0 + k)
        if k == 6:
            bag.flush()
    # The process dies here: no summary, no metadata.yaml, the last 3 messages unflushed.
    copy = tmp_path / 'copy.mcap'
    shutil.copy(bag.mcap_path, copy)
    bag.close()
    reader = open_bag(copy)
    assert [m.data for m in reader] == [cdr(STRING, data=str(k)) for k in range(7)]
    assert reader.topics['/chatter'].message_count == 7
    (problem,) = reader.problems
    assert 'no footer' in problem.message and problem.offset == copy.stat().st_size


def test_corrupt_chunk_is_skipped_and_the_rest_plays(tmp_path):
    written = write_sample_bag(tmp_path / 'full', n=12, flush_every=3)
    source = tmp_path / 'full' / 'full_0.mcap'
    start, length = chunk_offsets(source)[1]
    data = bytearray(source.read_bytes())
    middle = start + length // 2
    data[middle:middle + 8] = b'\xde\xad\xbe\xef' * 2  # inside the compressed bytes
    broken = tmp_path / 'corrupt.mcap'
    broken.write_bytes(bytes(data))
    reader = open_bag(broken)
    got = [(m.topic, m.data, m.log_time_ns) for m in reader]
    assert got == written[:6] + written[12:]
    assert [p.offset for p in reader.problems] == [start]
    assert 'chunk' in reader.problems[0].message


def not_bags(root):
    """Things that are not bags, each with what the error must say: {path: text}."""
    root.mkdir()
    (root / 'junk.mcap').write_bytes(np.random.default_rng(9).bytes(4096))
    (root / 'empty.mcap').write_bytes(b'')
    write_sample_bag(root / 'gone', n=2)
    (root / 'gone' / 'gone_0.mcap').unlink()
    (root / 'folder').mkdir()
    (root / 'folder' / 'notes.txt').write_text('no bag here')
    return {root / 'junk.mcap': 'not an MCAP file', root / 'empty.mcap': 'empty file',
            root / 'gone': 'listed in metadata.yaml but missing',
            root / 'folder': 'no metadata.yaml and no .mcap files',
            root / 'missing': 'no bag at'}


def test_not_a_bag_fails_at_open_saying_why(tmp_path):
    for path, why in not_bags(tmp_path / 'x').items():
        with pytest.raises((ValueError, FileNotFoundError), match=why):
            open_bag(path)
    # A split bag with one good file plays it and reports the other.
    bag = tmp_path / 'half'
    write_sample_bag(bag, n=3)
    (bag / 'half_1.mcap').write_bytes(b'garbage')
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())
    info['rosbag2_bagfile_information']['relative_file_paths'].append('half_1.mcap')
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(info))
    reader = open_bag(bag)
    assert len(list(reader)) == 6
    assert [(Path(p.path).name, p.message) for p in reader.problems] == [
        ('half_1.mcap', 'not an MCAP file (bad magic)')]


def tetrabot(*args, block=(), timeout=60):
    """
    Run the ``tetrabot`` command line in a fresh interpreter; return (status, stderr).

    ``block`` lists modules made unimportable (``sys.modules[name] = None``), as on
    a machine without them.
    """
    import subprocess
    import sys

    code = ('import sys\n'
            f'for name in {list(block)!r}:\n'
            '    sys.modules[name] = None\n'
            'from tetrabot_ros.tools.cli import main\n'
            f'sys.exit(main({list(map(str, args))!r}))\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=timeout)
    return done.returncode, done.stderr


def test_replay_of_a_non_bag_exits_1_with_one_line(tmp_path):
    for path, why in not_bags(tmp_path / 'x').items():
        status, err = tetrabot('replay', path)
        assert status == 1 and err.count('\n') == 1 and why in err, (path, err)
        assert err.startswith('tetrabot replay: error: ')


def test_record_into_an_unwritable_place_says_so(tmp_path):
    cases = {'/dev/full': 'cannot create the folder /dev/full: it exists and is not a folder',
             tmp_path / 'file' / 'bag': 'Not a directory',
             tmp_path / 'file' / 'bag.mcap': f'folder {tmp_path / "file"}: it exists and is not',
             '/proc/tetrabot_bag/x': 'cannot create the folder /proc/tetrabot_bag/x'}
    (tmp_path / 'file').write_text('')
    if os.geteuid() != 0:  # root writes into read-only folders
        (tmp_path / 'ro').mkdir(mode=0o555)
        cases[tmp_path / 'ro' / 'bag'] = 'Permission denied'
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('')
    cases[tmp_path / 'full'] = 'already exists and is not empty'
    for path, why in cases.items():
        status, err = tetrabot('record', '-o', path)
        assert status == 1 and err.count('\n') == 1 and why in err, (path, err)
        assert 'not empty' not in err or path == tmp_path / 'full', err


def test_bag_commands_without_the_bag_extra_say_how_to_install(tmp_path):
    from tetrabot_ros.bag import install_command

    write_sample_bag(tmp_path / 'bag', n=2)
    cases = [
        (['mcap'], ['record', '-o', tmp_path / 'rec'], 'mcap'),
        (['zstandard'], ['record', '-o', tmp_path / 'rec'], 'zstandard'),
        (['lz4'], ['record', '-o', tmp_path / 'rec', '--compression', 'lz4'], 'lz4'),
        (['mcap'], ['replay', tmp_path / 'bag'], 'mcap'),
        (['lz4', 'zstandard'], ['replay', tmp_path / 'bag'], 'zstandard and lz4'),
        (['mcap'], ['offline', tmp_path / 'bag', '-o', tmp_path / 'off'], 'mcap'),
        (['mcap_ros2'], ['offline', tmp_path / 'bag', '-o', tmp_path / 'off'],
         'mcap-ros2-support'),
    ]
    for block, args, missing in cases:
        status, err = tetrabot(*args, block=block)
        assert status == 1 and err.count('\n') == 1, (block, args, err)
        assert f': error: {missing} not installed' in err and install_command() in err, err
    assert not (tmp_path / 'rec').exists() and not (tmp_path / 'off').exists()
    # The rest of the package does not need it.
    everything = ['mcap', 'mcap_ros2', 'zstandard', 'lz4']
    status, err = tetrabot('gait', '--mode', 'forward', '--every', '50', block=everything)
    assert status == 0, err


def test_reader_without_the_codec_of_a_chunk_says_so_not_damaged(tmp_path):
    import subprocess
    import sys

    write_sample_bag(tmp_path / 'z', n=2, compression='zstd')
    code = ('import sys\n'
            "sys.modules['zstandard'] = None\n"
            'from tetrabot_ros.bag import BagExtraMissing, open_bag\n'
            'try:\n'
            f'    list(open_bag({str(tmp_path / "z")!r}))\n'
            'except BagExtraMissing as err:\n'
            '    print(err)\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60).stdout
    assert out.startswith('zstandard not installed'), out


# -- bags as rosbag2 writes them (built by hand from rosbag2's source, see the report) -------

ROSBAG2_QOS_V9 = (  # what Fast DDS offers as seen by rosbag2 Jazzy: history unknown, depth 0
    '- history: unknown\n  depth: 0\n  reliability: {rel}\n  durability: volatile\n'
    '  deadline:\n    sec: 9223372036\n    nsec: 854775807\n'
    '  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: automatic\n'
    '  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n'
    '  avoid_ros_namespace_conventions: false')
ROSBAG2_QOS_V8 = (
    '- history: 3\n  depth: 0\n  reliability: {rel}\n  durability: 2\n'
    '  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n'
    '  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n'
    '  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n'
    '  avoid_ros_namespace_conventions: false')


def rosbag2_style_bag(root, version=9, compression=CompressionType.LZ4, chunked=True,
                      old_paths=False):
    """
    Write a bag laid out as ``ros2 bag record -s mcap`` writes it (rosbag2_storage_mcap).

    Jazzy (v9): QoS policies by name, ``topic_type_hash`` channel key, the info in a
    ``rosbag2`` metadata record. Humble (v8 here): QoS as rmw integers, no hash,
    ``ROS_DISTRO`` in the record. ``old_paths``: relative_file_paths include the
    directory name, as rosbag2 wrote them before Humble. Chunk CRCs off
    (rosbag2 sets noChunkCRC).
    """
    name = 'rosbag2_2024_05_01-10_00_00'
    bag_dir = root / name
    bag_dir.mkdir()
    file_name = f'{name}_0.mcap'
    qos_text = ROSBAG2_QOS_V9 if version >= 9 else ROSBAG2_QOS_V8
    reliabilities = {'/joint_states': ('best_effort', 2), '/chatter': ('reliable', 1)}
    messages = []
    with open(bag_dir / file_name, 'wb') as stream:
        writer = Writer(stream, chunk_size=600, compression=compression, enable_crcs=False,
                        use_chunking=chunked)
        writer.start(profile='ros2', library='libmcap 1.4.0')
        ids = {}
        for topic, msgtype in (('/joint_states', JOINTS), ('/chatter', STRING)):
            schema = writer.register_schema(msgtype, 'ros2msg', definition(msgtype).encode())
            rel = reliabilities[topic][0 if version >= 9 else 1]
            metadata = {'offered_qos_profiles': qos_text.format(rel=rel)}
            if version >= 9:
                metadata['topic_type_hash'] = TS.hash_rihs01(msgtype)
            ids[topic] = writer.register_channel(topic, 'cdr', schema, metadata)
        for k in range(30):
            topic = '/chatter' if k % 3 == 2 else '/joint_states'
            data = cdr(STRING, data=f'c{k}') if topic == '/chatter' else joint_state(k)
            t = T0 + k * 20_000_000
            writer.add_message(ids[topic], t, data, publish_time=t - 7, sequence=k)
            messages.append((topic, data, t))
        info = {
            'version': version, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': 29 * 20_000_000},
            'starting_time': {'nanoseconds_since_epoch': T0}, 'message_count': 30,
            'topics_with_message_count': [
                {'topic_metadata': {
                    'name': topic, 'type': msgtype, 'serialization_format': 'cdr',
                    'offered_qos_profiles': (
                        yaml.safe_load(qos_text.format(rel=reliabilities[topic][0]))
                        if version >= 9 else qos_text.format(rel=reliabilities[topic][1])),
                    'type_description_hash': TS.hash_rihs01(msgtype) if version >= 9 else ''},
                 'message_count': count}
                for topic, msgtype, count in (('/joint_states', JOINTS, 20),
                                              ('/chatter', STRING, 10))],
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [f'{name}/{file_name}' if old_paths else file_name],
            'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': T0},
                       'duration': {'nanoseconds': 29 * 20_000_000}, 'message_count': 30}],
            'custom_data': None, 'ros_distro': 'jazzy' if version >= 9 else 'humble'}
        record = {'serialized_metadata': yaml.safe_dump(info, sort_keys=False)}
        if version < 9:
            record['ROS_DISTRO'] = 'humble'
        writer.add_metadata('rosbag2', record)
        writer.finish()
    (bag_dir / 'metadata.yaml').write_text(
        yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))
    return bag_dir, messages


@pytest.mark.parametrize('version,compression,chunked,old_paths', [
    (9, CompressionType.LZ4, True, False),
    (9, CompressionType.ZSTD, True, False),
    (9, CompressionType.NONE, False, False),  # preset 'fastwrite': no chunks
    (8, CompressionType.LZ4, True, True),
])
def test_reads_rosbag2_style_bags(tmp_path, version, compression, chunked, old_paths):
    bag_dir, messages = rosbag2_style_bag(tmp_path, version, compression, chunked, old_paths)
    reader = open_bag(bag_dir)
    assert [(m.topic, m.data, m.log_time_ns) for m in reader] == messages
    assert reader.problems == []
    joints = reader.topics['/joint_states']
    assert (joints.msg_type, joints.message_count) == (JOINTS, 20)
    (offer,) = joints.qos_profiles
    assert offer['reliability'] == 'best_effort' and offer['history'] == 'unknown'
    assert offer['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert reader.topics['/chatter'].qos_profiles[0]['reliability'] == 'reliable'
    assert joints.type_hash == (TS.hash_rihs01(JOINTS) if version >= 9 else '')
    assert reader.metadata['version'] == version
    qos, mixed = adapt_offer_to_recorded_offers(joints.qos_profiles)
    assert (qos['reliability'], qos['history'], qos['depth'], mixed) == (
        'best_effort', 'keep_last', 10, False)


def test_reads_split_bags_and_file_compressed_bags(tmp_path):
    import zstandard

    first = write_sample_bag(tmp_path / 'a', n=4)
    second = write_sample_bag(tmp_path / 'b', n=4)
    split = tmp_path / 'split'
    split.mkdir()
    shutil.copy(tmp_path / 'a' / 'a_0.mcap', split / 'split_0.mcap')
    compressed = zstandard.ZstdCompressor().compress((tmp_path / 'b' / 'b_0.mcap').read_bytes())
    (split / 'split_1.mcap.zstd').write_bytes(compressed)
    info = yaml.safe_load((tmp_path / 'a' / 'metadata.yaml').read_text())
    info['rosbag2_bagfile_information']['relative_file_paths'] = [
        'split_0.mcap', 'split_1.mcap.zstd', 'split_2.mcap']
    (split / 'metadata.yaml').write_text(yaml.safe_dump(info))
    reader = open_bag(split)
    # The same times twice: the second file's messages follow the first's.
    assert [(m.topic, m.data) for m in reader] == [(t, d) for t, d, _ in first + second]
    assert reader.topics['/joints'].message_count == 8
    assert [Path(p.path).name for p in reader.problems] == ['split_2.mcap']


def test_reads_a_bag_written_by_rosbags(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer as RosbagsWriter

    path = tmp_path / 'by_rosbags'
    with RosbagsWriter(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/chatter', STRING, typestore=TS)
        for k in range(5):
            writer.write(conn, T0 + k, cdr(STRING, data=f'r{k}'))
    reader = open_bag(path)
    assert [m.data for m in reader] == [cdr(STRING, data=f'r{k}') for k in range(5)]
    assert reader.topics['/chatter'].msg_type == STRING and reader.problems == []


# -- timing ------------------------------------------------------------------------------------

class FakeClock:
    """A monotonic ns clock that moves only when slept on."""

    def __init__(self):
        self.now = 5_000_000_000

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        assert seconds > 0
        self.now += int(round(seconds * 1e9))


def test_scheduler_maps_bag_time_with_rate_pause_and_jumps():
    clock = FakeClock()
    sched = ReplayScheduler(T0, rate=2.0, clock=clock)
    assert sched.seconds_until(T0 + 1_000_000_000) == pytest.approx(0.5)
    clock.sleep(0.25)
    assert sched.bag_now() == T0 + 500_000_000
    sched.pause()
    clock.sleep(10)
    assert sched.bag_now() == T0 + 500_000_000
    assert math.isinf(sched.seconds_until(T0 + 600_000_000))
    assert math.isinf(sched.seconds_until(T0 + 400_000_000))  # nothing is due while paused
    sched.resume()
    assert sched.seconds_until(T0 + 400_000_000) == pytest.approx(-0.1)
    sched.set_rate(0.5)  # no jump at the change
    assert sched.bag_now() == T0 + 500_000_000
    clock.sleep(1)
    assert sched.bag_now() == T0 + 1_000_000_000
    sched.jump_to(T0)
    assert sched.bag_now() == T0 and sched.toggle_pause() is True and sched.paused
    with pytest.raises(ValueError):
        sched.set_rate(0)
    with pytest.raises(ValueError):
        ReplayScheduler(T0, rate=-1)


class Msg:
    def __init__(self, t):
        self.log_time_ns = t


def test_paced_releases_each_message_at_its_time():
    clock = FakeClock()
    gaps = [0, 100, 100, 300, 0, 50]
    times = np.cumsum(gaps) * 1_000_000 + T0 + 200_000_000  # first message 0.2 s in
    for rate in (1.0, 4.0):
        start = clock.now
        sched = ReplayScheduler(T0, rate=rate, clock=clock)
        released = [(clock.now - start) / 1e9
                    for _ in paced([Msg(t) for t in times], sched, sleep=clock.sleep)]
        assert released == pytest.approx([(t - T0) / 1e9 / rate for t in times], abs=1e-6)


def test_paced_waits_while_paused_and_plays_next_on_request():
    clock = FakeClock()
    sched = ReplayScheduler(T0, paused=True, clock=clock)
    requests = []
    idle_calls = []

    def idle():
        idle_calls.append(clock.now)
        if len(idle_calls) == 40:
            requests.append(True)  # "play next" after 40 idle rounds (2 s)
        if len(idle_calls) == 80:
            sched.resume()

    out = paced([Msg(T0 + 10**9), Msg(T0 + 2 * 10**9)], sched, sleep=clock.sleep, idle=idle,
                release=lambda: bool(requests and requests.pop()))
    first = next(out)
    assert first.log_time_ns == T0 + 10**9 and sched.paused
    assert len(idle_calls) == 40  # held back until the request
    second = next(out)
    # Resumed at idle 80 with bag time at the first message: one more bag second to wait.
    assert second.log_time_ns == T0 + 2 * 10**9
    assert (clock.now - idle_calls[79]) / 1e9 == pytest.approx(1.0, abs=0.06)
    stopped = paced([Msg(T0 + 10**12)], ReplayScheduler(T0, clock=clock), sleep=clock.sleep,
                    should_stop=lambda: clock.now > idle_calls[-1] + 10**9)
    assert list(stopped) == []


def test_remap_rules_and_progress_line():
    assert parse_remaps(['/a:=/b', 'c:=/d/e']) == {'/a': '/b', 'c': '/d/e'}
    for bad in (['/a'], [':=/b'], ['/a:='], ['/a:=/b:=/c']):
        with pytest.raises(ValueError, match='old_topic:=new_topic'):
            parse_remaps(bad)
    line = format_progress(T0 + 5 * 10**9, T0, T0 + 20 * 10**9, 1.5, False, width=20)
    assert line.startswith('[#####---------------]') and '5.00 / 20.00 s' in line
    assert 'rate 1.50' in line and 'Playing' in line
    assert 'Paused' in format_progress(T0, T0, T0, 1.0, True)


def test_mcap_record_framing_matches_the_spec(tmp_path):
    """Our scan's view of the file: magic, then opcode/length records up to the footer."""
    write_sample_bag(tmp_path / 'f', n=2)
    data = (tmp_path / 'f' / 'f_0.mcap').read_bytes()
    assert data[:8] == data[-8:] == b'\x89MCAP0\r\n'
    pos, opcodes = 8, []
    while pos < len(data) - 8:
        opcode, length = struct.unpack_from('<BQ', data, pos)
        opcodes.append(opcode)
        pos += 9 + length
    assert pos == len(data) - 8 and opcodes[0] == 0x01 and opcodes[-1] == 0x02
    assert 0x06 in opcodes and 0x0C in opcodes and 0x0F in opcodes  # chunk, metadata, data end


# --- issue 13 item 6: topic selection, QoS overrides, playback end, read-ahead, splitting ---

def test_topic_selection_follows_rosbag2():
    from tetrabot_ros.bag.selection import TopicSelection

    names = ['/a/cmd', '/a/state', '/b/cmd', '/_hidden/x', '/a/_raw']
    every = TopicSelection()
    assert [n for n in names if every.wanted(n)] == names
    assert [n for n in names if TopicSelection(include_hidden=False).wanted(n)] == [
        '/a/cmd', '/a/state', '/b/cmd']
    picked = TopicSelection(topics=['/b/cmd'], regex='^/a/', exclude_regex='raw$',
                            exclude_topics=['/a/state'])
    assert [n for n in names if picked.wanted(n)] == ['/a/cmd', '/b/cmd']
    assert [n for n in names if TopicSelection(exclude_regex='cmd').wanted(n)] == [
        '/a/state', '/_hidden/x', '/a/_raw']
    with pytest.raises(ValueError, match=r"--exclude-regex '\(' is not a valid"):
        TopicSelection(exclude_regex='(')


OVERRIDES = """\
/replayed/cmd:
  history: keep_last
  depth: 3
  reliability: best_effort
  durability: transient_local
  deadline:
    sec: 1
    nsec: 500
/other:
  history: keep_all
"""


def test_qos_overrides_are_read_in_rosbag2s_format(tmp_path):
    from tetrabot_ros.bag.qos import load_overrides

    path = tmp_path / 'qos.yaml'
    path.write_text(OVERRIDES)
    overrides = load_overrides(path)
    assert set(overrides) == {'/replayed/cmd', '/other'}
    cmd = overrides['/replayed/cmd']
    assert (cmd['history'], cmd['depth'], cmd['reliability'], cmd['durability']) == (
        'keep_last', 3, 'best_effort', 'transient_local')
    assert cmd['deadline'] == {'sec': 1, 'nsec': 500}
    assert cmd['liveliness'] == 'system_default'     # not given: rmw's default
    assert overrides['/other']['history'] == 'keep_all'
    path.write_text('')
    assert load_overrides(path) == {}


@pytest.mark.parametrize('text, line, what', [
    (OVERRIDES.replace('best_effort', 'mostly'), 4, "unknown QoS reliability 'mostly'"),
    (OVERRIDES.replace('depth: 3', 'depht: 3'), 3, "unexpected key 'depht'"),
    (OVERRIDES.replace('depth: 3', 'depth: -3'), 3, 'depth must be an integer >= 0'),
    (OVERRIDES.replace('    nsec: 500\n', ''), 7, 'exactly sec and nsec'),
    (OVERRIDES.replace('keep_all', 'keep_last'), 10, 'gives no depth'),
    ('/x: [1, 2]\n', 1, 'must be a mapping'),
    ('/x:\n  depth: 3\n  reliability: [\n', 4, 'not YAML'),
])
def test_a_bad_qos_override_file_names_the_line(tmp_path, text, line, what):
    from tetrabot_ros.bag.qos import load_overrides

    path = tmp_path / 'qos.yaml'
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        load_overrides(path)
    assert str(err.value).startswith(f'{path}:{line}: '), str(err.value)
    assert what in str(err.value)


def test_playback_end_is_the_later_of_duration_and_until():
    from collections import namedtuple

    from tetrabot_ros.bag.schedule import playback_end_ns, until

    assert playback_end_ns(T0) is None
    assert playback_end_ns(T0, duration_s=1.5) == T0 + 1_500_000_000
    assert playback_end_ns(T0, until_ns=T0 + 7) == T0 + 7
    assert playback_end_ns(T0, duration_s=1.0, until_ns=T0 + 5) == T0 + 10**9
    assert playback_end_ns(T0, duration_s=0.0) == T0
    message = namedtuple('message', 'log_time_ns')
    messages = [message(T0 + k) for k in range(10)]
    assert list(until(iter(messages), T0 + 3)) == messages[:4]
    assert list(until(iter(messages), None)) == messages


def test_read_ahead_keeps_order_raises_the_producers_error_and_stops():
    import threading

    from tetrabot_ros.bag.schedule import read_ahead

    assert list(read_ahead(iter(range(1000)), 7)) == list(range(1000))
    assert list(read_ahead(iter(range(5)), 0)) == list(range(5))

    def broken():
        yield 1
        raise ValueError('chunk 2 is damaged')
    with pytest.raises(ValueError, match='chunk 2'):
        list(read_ahead(broken(), 4))
    produced = []

    def endless():
        k = 0
        while True:
            produced.append(k)
            yield k
            k += 1
    reader = read_ahead(endless(), 5)
    assert [next(reader) for _ in range(3)] == [0, 1, 2]
    reader.close()   # the producer thread ends; it produced at most the queue's worth ahead
    assert not [t for t in threading.enumerate() if t.name == 'tetrabot_read_ahead']
    assert len(produced) <= 3 + 5 + 1


@pytest.mark.parametrize('limit', [{'max_file_duration_s': 1.0}, {'max_file_size': 1500}])
def test_split_recording_is_one_bag_of_several_files(tmp_path, limit):
    """As rosbag2's split: NAME_0.mcap, NAME_1.mcap, ... in metadata.yaml, each file whole."""
    from tetrabot_ros.bag import read_metadata_yaml

    path = tmp_path / 'split'
    with BagWriter(path, **limit) as bag:
        bag.add_topic('/chatter', STRING, definition=definition(STRING))
        for k in range(40):
            bag.write('/chatter', cdr(STRING, data=f'message {k:03d}' + 'x' * 50),
                      T0 + k * 100_000_000)
    info = read_metadata_yaml(path)
    files = info['relative_file_paths']
    assert len(files) >= 3 and files == [f'split_{n}.mcap' for n in range(len(files))]
    assert sorted(p.name for p in path.iterdir()) == sorted(files + ['metadata.yaml'])
    assert sum(f['message_count'] for f in info['files']) == info['message_count'] == 40
    assert info['files'][1]['starting_time']['nanoseconds_since_epoch'] > T0
    if 'max_file_duration_s' in limit:
        assert [f['message_count'] for f in info['files']] == [10, 10, 10, 10]
    else:
        sizes = [(path / f).stat().st_size for f in files]
        assert max(sizes) < 1500 + 2000, sizes   # the limit plus one chunk and the summary
    with AnyReader([path], default_typestore=TS) as reader:
        got = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert got == [f'message {k:03d}' + 'x' * 50 for k in range(40)]
    for name in files:   # each file is a complete MCAP file of its own
        with open(path / name, 'rb') as stream:
            assert make_reader(stream).get_summary().statistics.message_count > 0
    reader = open_bag(path)
    assert reader.problems == [] and reader.message_count == 40
    with pytest.raises(ValueError, match='cannot be split'):
        BagWriter(tmp_path / 'one.mcap', max_file_size=10)


@pytest.mark.parametrize('argv, what', [
    (['replay', 'bag', '-x', '('], "'(' is not a valid regular expression"),
    (['replay', 'bag', '--regex', '[a-'], 'is not a valid regular expression'),
    (['record', '--exclude', '*cmd'], 'is not a valid regular expression'),
    (['replay', 'bag', '--no-such-flag'], 'unrecognized arguments: --no-such-flag'),
    (['replay', 'bag', '--wait-for-subscribers', '0'], 'at least 1 subscriber'),
    (['replay', 'bag', '--playback-until-sec', '1', '--playback-until-nsec', '1'],
     'not allowed with argument'),
])
def test_bad_flags_exit_2_with_a_message(argv, what, capsys):
    from tetrabot_ros.tools.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert what in capsys.readouterr().err


def test_bad_qos_override_file_exits_1_naming_the_line(tmp_path, capsys):
    from tetrabot_ros.tools.cli import main

    bag = tmp_path / 'bag'
    with BagWriter(bag) as writer:
        writer.add_topic('/chatter', STRING, definition=definition(STRING))
        writer.write('/chatter', cdr(STRING, data='x'), T0)
    qos = tmp_path / 'qos.yaml'
    qos.write_text('/chatter:\n  depth: 1\n  reliability: sometimes\n')
    for argv in (['replay', str(bag)], ['record', '-o', str(tmp_path / 'rec')]):
        assert main(argv + ['--qos-profile-overrides-path', str(qos)]) == 1
        assert f'{qos}:3: unknown QoS reliability' in capsys.readouterr().err
    assert not (tmp_path / 'rec').exists()   # refused before anything is created


# --- issue 13 item 6: the writer's own MCAP records --------------------------------------

def drive_mcap_writer(writer):
    """Make the same calls on ``writer``: two schemas and channels, many chunks."""
    writer.start(profile='ros2', library='test')
    string = writer.register_schema(STRING, 'ros2msg', definition(STRING).encode())
    chatter = writer.register_channel('/chatter', 'cdr', string, {'offered_qos_profiles': 'q'})
    for k in range(300):
        t = T0 + k * 10_000_000 - (k % 7 == 3) * 25_000_000   # some out of log-time order
        writer.add_message(chatter, t, cdr(STRING, data=f'hello {k}' * (k % 5)), t - 9, k)
        if k == 100:
            joints = writer.register_channel(
                '/joints', 'cdr', writer.register_schema(JOINTS, 'ros2msg', b''), {})
        if k > 100:
            writer.add_message(joints, t + 1, joint_state(k), t, 2**32 - 1 - k)
        if k == 200:
            writer.flush()
    writer.add_metadata('rosbag2', {'serialized_metadata': 'x: 1'})
    writer.finish()


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_mcap_stream_writes_the_bytes_mcaps_writer_writes(tmp_path, compression):
    """Write with BagWriter's McapStream the bytes of mcap.writer.Writer, CRCs valid."""
    from tetrabot_ros.bag.writer import McapStream

    ours, theirs = tmp_path / 'ours.mcap', tmp_path / 'theirs.mcap'
    with open(ours, 'wb') as stream:
        drive_mcap_writer(McapStream(stream, chunk_size=2000, compression=compression))
    with open(theirs, 'wb') as stream:
        kind = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}[compression]
        drive_mcap_writer(Writer(stream, chunk_size=2000, compression=kind))
    data = ours.read_bytes()
    assert data == theirs.read_bytes()
    with open(ours, 'rb') as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) > 10
        assert summary.statistics.message_count == 300 + 199
        indexed = [(m.channel_id, m.log_time, m.sequence, m.data)
                   for _, _, m in reader.iter_messages(log_time_order=False)]
    assert len(indexed) == 499 and indexed[-1][2] == 2**32 - 1 - 299
    bag = open_bag(ours)
    assert bag.problems == [] and bag.message_count == 499


def test_writer_takes_bytearray_and_memoryview_of_any_item_size(tmp_path):
    """Stored are the bytes of the buffer, whatever its item size."""
    values = np.arange(3, dtype=np.float64)
    with BagWriter(tmp_path / 'views', compression='none') as bag:
        bag.add_topic('/v', STRING, definition=definition(STRING))
        bag.write('/v', memoryview(values), T0)
        bag.write('/v', bytearray(b'abc'), T0 + 1)
    assert [m.data for m in open_bag(tmp_path / 'views')] == [values.tobytes(), b'abc']
