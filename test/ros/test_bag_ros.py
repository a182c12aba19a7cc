"""
``tetrabot record`` and ``tetrabot replay`` over DDS, as real processes.

Each test runs on its own ROS_DOMAIN_ID (fixture ``ros_env``). The recorded files
are checked with two readers that are not ours (rosbags, mcap-ros2-support);
replay is checked by a subscriber in the test process: bytes, order, and the
gaps between messages with tolerances for a busy machine.
"""

import os
import signal
import time

from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from tetrabot_ros.bag import BagWriter, message_definition, open_bag, qos_profile
from tetrabot_ros.bag import read_metadata_yaml, type_description_hash
from tetrabot_ros.bag.msgdefs import split_definition

rclpy = pytest.importorskip('rclpy')
qos = pytest.importorskip('rclpy.qos')
serialize_message = pytest.importorskip('rclpy.serialization').serialize_message
Clock = pytest.importorskip('rosgraph_msgs.msg').Clock
JointState = pytest.importorskip('sensor_msgs.msg').JointState
String = pytest.importorskip('std_msgs.msg').String
Int32 = pytest.importorskip('std_msgs.msg').Int32
Duration = pytest.importorskip('rclpy.duration').Duration

pytestmark = pytest.mark.ros   # rclpy messages; all but the first start `tetrabot` over DDS
TS = get_typestore(Stores.ROS2_JAZZY)
T0 = 1_714_557_600_000_000_000


def test_definitions_from_installed_msg_files_match_rosbags_and_rosidl():
    encoding, text = message_definition('sensor_msgs/msg/JointState')
    assert encoding == 'ros2msg'
    sections = split_definition(text)
    assert [name for name, _ in sections] == ['', 'std_msgs/Header', 'builtin_interfaces/Time']
    # Each section parses to the same fields as rosbags' own Jazzy type store.
    for (name, body), msgtype in zip(sections, ['sensor_msgs/msg/JointState',
                                                'std_msgs/msg/Header',
                                                'builtin_interfaces/msg/Time']):
        parsed = get_types_from_msg(body, msgtype)[msgtype]
        assert parsed[1] == TS.fielddefs[msgtype][1], name
    # The hash rosidl installed is the RIHS01 of the definition (as rosbags computes it).
    for msgtype in ('sensor_msgs/msg/JointState', 'std_msgs/msg/String'):
        assert type_description_hash(msgtype) == TS.hash_rihs01(msgtype)
    # rclpy's serialization decodes with the definition through mcap-ros2-support.
    decode = generate_dynamic('sensor_msgs/msg/JointState', text)['sensor_msgs/msg/JointState']
    msg = JointState(name=['a', 'b'], position=[1.5, -2.0])
    msg.header.stamp.sec, msg.header.frame_id = 7, 'base'
    decoded = decode(serialize_message(msg))
    assert (decoded.name, list(decoded.position), decoded.header.stamp.sec) == (
        ['a', 'b'], [1.5, -2.0], 7)


def wait_matched(node, publishers, timeout=20.0):
    """Spin until every publisher has a subscriber."""
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers),
                           timeout), 'the other process never subscribed'


@pytest.mark.slow
def test_record_all_topics_until_sigint_loses_nothing(ros_env, ros_node, start_node, tmp_path):
    out = tmp_path / 'rec'
    rec = start_node('tetrabot', args=['record', '-o', str(out), '--polling-interval', '50'])
    chatter = ros_node.create_publisher(String, '/bag_test/chatter', 10)
    joints = ros_node.create_publisher(JointState, '/bag_test/joints', qos.qos_profile_sensor_data)
    wait_matched(ros_node, [chatter, joints])
    sent = {'/bag_test/chatter': [], '/bag_test/joints': []}
    before = time.time_ns()
    for k in range(40):
        state = JointState(name=['limb1'], position=[0.01 * k])
        state.header.stamp.sec = k
        chatter.publish(String(data=f'tetrabot {k}'))
        joints.publish(state)
        sent['/bag_test/chatter'].append(f'tetrabot {k}')
        sent['/bag_test/joints'].append((k, ['limb1'], [0.01 * k]))
        time.sleep(0.01)   # the stimulus: 100 Hz traffic, not a wait for anything
    after = time.time_ns()
    rec.signal(signal.SIGINT)  # at once: the last messages may still be on their way
    assert rec.wait(timeout=20) == 0, rec.output()
    assert 'Recorded' in rec.output()
    assert (out / 'metadata.yaml').is_file() and (out / 'rec_0.mcap').is_file()

    # rosbags: every message, in order. (Bytes are not compared with serialize_message:
    # CDR padding bytes are not defined.)
    with AnyReader([out], default_typestore=TS) as reader:
        got = {topic: [] for topic in sent}
        times = []
        for conn, t, raw in reader.messages():
            if conn.topic in got:
                msg = reader.deserialize(raw, conn.msgtype)
                got[conn.topic].append(
                    msg.data if conn.topic.endswith('chatter') else
                    (msg.header.stamp.sec, msg.name, pytest.approx(list(msg.position))))
                times.append(t)
    assert got == sent
    assert before <= times[0] and times[-1] <= after + 10**9
    assert times == sorted(times)

    # mcap-ros2-support: schemas, QoS and type hash as offered, every message decodes.
    with open(out / 'rec_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        channels = {c.topic: c for c in reader.get_summary().channels.values()}
        decoded = [(c.topic, d) for _, c, _, d in reader.iter_decoded_messages(
            topics=list(sent))]
    assert [d.data for t, d in decoded if t == '/bag_test/chatter'] == [
        f'tetrabot {k}' for k in range(40)]
    assert [d.header.stamp.sec for t, d in decoded if t == '/bag_test/joints'] == list(range(40))
    info = open_bag(out).topics
    assert info['/bag_test/joints'].qos_profiles[0]['reliability'] == 'best_effort'
    assert info['/bag_test/chatter'].qos_profiles[0]['reliability'] == 'reliable'
    endpoint = ros_node.get_publishers_info_by_topic('/bag_test/joints')[0]
    assert channels['/bag_test/joints'].metadata['topic_type_hash'] == str(
        endpoint.topic_type_hash)


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_record_ends_at_the_signal_and_closes_the_bag(ros_env, ros_node, start_node, tmp_path,
                                                      sig):
    """
    A steady 20 Hz topic, then a signal: received before it is kept, nothing after it.

    The bag is closed (summary, metadata.yaml) whichever of the three signals a user,
    a demo or a closing terminal sends.
    """
    out = tmp_path / 'steady'
    rec = start_node('tetrabot', args=['record', '-o', str(out), '/bag_test/steady'])
    pub = ros_node.create_publisher(String, '/bag_test/steady', 10)
    wait_matched(ros_node, [pub])
    sent = []  # (time.time_ns() at publish, payload)
    next_at = [time.monotonic()]

    def publish_until(condition, deadline):  # every 50 ms, one cadence across the signal
        while not condition() and time.monotonic() < deadline:
            if time.monotonic() >= next_at[0]:
                data = f'steady {len(sent)}'
                sent.append((time.time_ns(), data))
                pub.publish(String(data=data))
                next_at[0] += 0.05
            time.sleep(0.002)

    publish_until(lambda: False, time.monotonic() + 2.0)   # the stimulus: 2 s of traffic
    signal_ns, signalled = time.time_ns(), time.monotonic()
    rec.signal(sig)
    publish_until(lambda: rec.proc.poll() is not None, signalled + 20.0)
    exit_s = time.monotonic() - signalled
    assert rec.wait(timeout=1) == 0, rec.output()
    assert exit_s < 2.0, rec.output()  # the goal is 0.5 s; the figure is printed
    assert (out / 'metadata.yaml').is_file(), rec.output()
    reader = open_bag(out)
    assert reader.problems == []  # summary and footer complete
    with AnyReader([out], default_typestore=TS) as bag:
        got = [(t, bag.deserialize(raw, c.msgtype).data) for c, t, raw in bag.messages()]
    before = sum(t < signal_ns for t, _ in sent)
    print(f'\n{signal.Signals(sig).name}: exit {exit_s:.3f} s after the signal; last message '
          f'received {(got[-1][0] - signal_ns) / 1e6:+.1f} ms from it; {len(got)} recorded '
          f'of {before} sent before it')
    # Log time is the receive time; 20 ms allow for delivering the signal on a busy machine.
    late = [(t - signal_ns) / 1e6 for t, _ in got if t > signal_ns + 20_000_000]
    assert late == [], f'recorded messages received {late} ms after the signal'
    # Everything sent well before the signal was received before it (loopback, reliable).
    expected = [data for t, data in sent if t < signal_ns - 300_000_000]
    assert [data for _, data in got][:len(expected)] == expected
    assert len(expected) >= 30


@pytest.mark.slow
def test_record_named_topic_only(ros_env, ros_node, start_node, tmp_path):
    out = tmp_path / 'named'
    rec = start_node('tetrabot', args=['record', '-o', str(out), 'bag_test/wanted',
                                       '--compression', 'lz4'])
    wanted = ros_node.create_publisher(Int32, '/bag_test/wanted', 10)
    other = ros_node.create_publisher(Int32, '/bag_test/other', 10)
    wait_matched(ros_node, [wanted])
    for k in range(5):
        wanted.publish(Int32(data=k))
        other.publish(Int32(data=-k))
    # The recorder keeps what it received before the signal: let the reliable writer
    # see every message acknowledged (received) first.
    assert wanted.wait_for_all_acked(Duration(seconds=10))
    rec.signal(signal.SIGINT)
    assert rec.wait(timeout=20) == 0, rec.output()
    reader = open_bag(out)
    assert set(reader.topics) == {'/bag_test/wanted'}
    assert [m.data for m in reader] == [serialize_message(Int32(data=k)) for k in range(5)]
    assert other.get_subscription_count() == 0


@pytest.mark.slow
def test_killed_recorder_keeps_what_it_flushed(ros_env, ros_node, start_node, tmp_path):
    out = tmp_path / 'killed'
    rec = start_node('tetrabot', args=['record', '-o', str(out), '/bag_test/power',
                                       '--flush-interval', '0.2'])
    pub = ros_node.create_publisher(Int32, '/bag_test/power', 10)
    wait_matched(ros_node, [pub])
    for k in range(20):
        pub.publish(Int32(data=k))
        time.sleep(0.01)   # the stimulus: 100 Hz traffic across flushes
    expected = [serialize_message(Int32(data=k)) for k in range(20)]
    # The open recording is readable: wait until every message has been flushed to it.
    assert ros_node.spin_until(lambda: [m.data for m in open_bag(out)] == expected, 20), \
        rec.output()
    rec.signal(signal.SIGKILL)  # power cut: no summary, no metadata.yaml
    rec.wait(timeout=10)
    assert not (out / 'metadata.yaml').exists()
    reader = open_bag(out)
    assert [m.data for m in reader] == expected
    (problem,) = reader.problems
    assert 'no footer' in problem.message


GAPS_MS = [0, 120, 60, 250, 40, 180, 100, 100, 300, 60]


def write_replay_bag(path, cut=False):
    """/bag_src/chatter messages at GAPS_MS, plus an Int32 topic and one of an unknown type."""
    times, payloads = [], []
    bag = BagWriter(path)
    bag.add_topic('/bag_src/chatter', 'std_msgs/msg/String', qos_profiles=[qos_profile()])
    bag.add_topic('/bag_src/count', 'std_msgs/msg/Int32',
                  qos_profiles=[qos_profile(reliability='best_effort')])
    bag.add_topic('/bag_src/odd', 'no_such_msgs/msg/Thing', definition='')
    t = T0
    for k, gap in enumerate(GAPS_MS):
        t += gap * 1_000_000
        data = serialize_message(String(data=f'replayed {k}'))
        bag.write('/bag_src/chatter', data, t)
        bag.write('/bag_src/count', serialize_message(Int32(data=k)), t + 1000)
        bag.write('/bag_src/odd', b'\x00\x01\x00\x00', t + 2000)
        times.append(t)
        payloads.append(data)
        if cut and k == 4:
            bag.flush()
    if cut:
        size = os.path.getsize(bag.mcap_path)
        bag.close()
        data = bag.mcap_path.read_bytes()
        broken = path.parent / 'broken.mcap'
        broken.write_bytes(data[:size + 40])  # the first chunk and 40 bytes of the next record
        return broken, times[:5], payloads[:5], size
    bag.close()
    return path, times, payloads, None


def unpadded(received, sent):
    """Whether ``received`` is ``sent`` plus the zero padding DDS adds up to 4-byte alignment."""
    pad = received[len(sent):]
    return received[:len(sent)] == sent and pad == bytes(len(pad)) and len(pad) < 4


def same_payloads(received, sent):
    """Whether two lists of serialized messages are equal up to the trailing padding."""
    return len(received) == len(sent) and all(map(unpadded, received, sent))


def start_replay(ros_node, start_node, bag, extra, subscriptions):
    """
    Start ``tetrabot replay`` paused, wait until it publishes to ``subscriptions``, resume.

    Resuming with SIGUSR1 once matched keeps discovery time out of what is measured.
    """
    proc = start_node('tetrabot', args=['replay', str(bag), '--start-paused', *extra])
    assert ros_node.spin_until(
        lambda: all(s.get_publisher_count() > 0 for s in subscriptions), 20), proc.output()
    # The player matches a subscriber it sees in its graph before publishing to it; give
    # its graph time to list ours (discovery is not symmetric). Not a condition yet: the
    # player's graph cannot be seen from here (it neither spins nor says when it matched).
    ros_node.spin_until(lambda: False, 1.0)
    proc.signal(signal.SIGUSR1)
    return proc


def drained(*received):
    """Return a condition that is true once a spin took no new message (queues empty)."""
    seen = -1

    def condition():
        nonlocal seen
        count = sum(map(len, received))
        done, seen = count == seen, count
        return done
    return condition


def run_replay(ros_node, start_node, bag, extra, topic='/bag_dst/chatter', clock=False,
               timeout=40.0):
    """Replay ``bag`` into subscribers in this process; return what arrived and the output."""
    got, clocks, counts = [], [], []
    subs = [ros_node.create_subscription(String, topic, lambda data: got.append(
        (time.monotonic(), data)), 100, raw=True)]
    best_effort = qos.QoSProfile(depth=100, reliability=qos.ReliabilityPolicy.BEST_EFFORT)
    counter = ros_node.create_subscription(Int32, '/bag_src/count', counts.append, best_effort)
    if '--topics' not in extra:
        subs.append(counter)
    if clock:
        subs.append(ros_node.create_subscription(Clock, '/clock', clocks.append, best_effort))
    proc = start_replay(ros_node, start_node, bag, extra, subs)
    assert ros_node.spin_until(lambda: proc.proc.poll() is not None, timeout), proc.output()
    # The player exits once its reliable subscribers acknowledged: take what is queued.
    assert ros_node.spin_until(drained(got, counts, clocks), 10.0)
    assert proc.wait() == 0, proc.output()
    return got, counts, clocks, proc.output()


@pytest.mark.slow
def test_replay_bytes_order_timing_remap_topics_clock(ros_env, ros_node, start_node, tmp_path):
    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    got, counts, clocks, output = run_replay(
        ros_node, start_node, bag, ['--remap', '/bag_src/chatter:=/bag_dst/chatter',
                                    '--topics', '/bag_src/chatter', '--clock', '50'],
        clock=True)
    assert same_payloads([data for _, data in got], payloads), output
    assert counts == []  # not in --topics
    recorded = np.diff(times) / 1e9
    replayed = np.diff([t for t, _ in got])
    assert np.all(np.abs(replayed - recorded) < 0.08), (recorded, replayed)
    assert abs(replayed.sum() - recorded.sum()) < 0.1
    bag_times = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    assert len(bag_times) > 20  # 1.2 s of playback at 50 Hz
    assert bag_times == sorted(bag_times)
    # The last /clock may be lost as the player exits: the one before is at most 20 ms older.
    assert T0 <= bag_times[0] and abs(bag_times[-1] - times[-1]) < 10**8
    assert 'no_such_msgs' not in output  # not asked for, so not even loaded


@pytest.mark.slow
def test_replay_rate_offset_and_unknown_type(ros_env, ros_node, start_node, tmp_path):
    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    offset = (times[3] - T0) / 1e9 - 0.01  # start just before the 4th message
    got, counts, _, output = run_replay(
        ros_node, start_node, bag, ['--rate', '2', '--start-offset', str(offset),
                                    '--remap', '/bag_src/chatter:=/bag_dst/chatter'])
    assert same_payloads([data for _, data in got], payloads[3:]), output
    assert sorted(m.data for m in counts) == list(range(3, 10))  # best effort, loopback
    recorded = np.diff(times[3:]) / 1e9 / 2
    replayed = np.diff([t for t, _ in got])
    assert abs(replayed.sum() - recorded.sum()) < 0.1, (recorded, replayed)
    assert 'skipping /bag_src/odd' in output and 'no_such_msgs/msg/Thing' in output


@pytest.mark.slow
def test_replay_of_a_truncated_bag_plays_what_is_intact(ros_env, ros_node, start_node, tmp_path):
    broken, times, payloads, size = write_replay_bag(tmp_path / 'src', cut=True)
    got, _, _, output = run_replay(ros_node, start_node, broken,
                                   ['--remap', '/bag_src/chatter:=/bag_dst/chatter'])
    assert same_payloads([data for _, data in got], payloads), output
    assert f'at byte {size}' in output and 'truncated' in output
    assert 'Published 10 messages' in output  # 5 chatter + 5 count; /bag_src/odd skipped


@pytest.mark.slow
def test_replay_loops_until_stopped(ros_env, ros_node, start_node, tmp_path):
    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    got = []
    sub = ros_node.create_subscription(String, '/bag_src/chatter',
                                       lambda data: got.append(data), 100, raw=True)
    proc = start_replay(ros_node, start_node, bag, ['--loop', '--rate', '4', '--topics',
                                                    '/bag_src/chatter'], [sub])
    assert ros_node.spin_until(lambda: len(got) >= 2 * len(payloads) + 2, 40), proc.output()
    proc.signal(signal.SIGINT)
    assert proc.wait(timeout=10) == 0
    assert same_payloads(got[:2 * len(payloads)], payloads * 2)


@pytest.mark.slow
def test_replay_start_paused_resumes_on_space(ros_env, ros_node, tmp_path):
    import pty
    import subprocess

    from conftest import executable

    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    got = []
    sub = ros_node.create_subscription(String, '/bag_src/chatter',
                                       lambda data: got.append(data), 100, raw=True)
    master, slave = pty.openpty()  # a terminal on stdin, as a user at the keyboard
    log = tmp_path / 'paused.log'
    with open(log, 'wb') as out:
        proc = subprocess.Popen(
            [executable('tetrabot'), 'replay', str(bag), '--start-paused', '--rate', '4',
             '--topics', '/bag_src/chatter'], stdin=slave, stdout=out, stderr=out,
            env=ros_env, start_new_session=True)
    os.close(slave)
    try:
        assert ros_node.spin_until(lambda: sub.get_publisher_count() > 0, 20), log.read_text()
        ros_node.spin_until(lambda: False, 1.0)   # a window in which nothing may come
        assert got == [] and proc.poll() is None  # paused: nothing comes
        os.write(master, b' ')
        assert ros_node.spin_until(lambda: len(got) == len(payloads), 20), (log.read_text(), got)
        assert proc.wait(timeout=10) == 0
        assert same_payloads(got, payloads)
        assert 'Resumed' in log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)


# --- issue 13 item 6: the player on par with ros2 bag play, and the recorder's new flags ---

def test_replay_with_wait_for_subscribers_delivers_everything_to_a_late_subscriber(
        ros_env, ros_node, start_node, tmp_path):
    """No sleep, no --delay: the player holds bag time until the subscriber matched."""
    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    proc = start_node('tetrabot', args=['replay', str(bag), '--topics', '/bag_src/chatter',
                                        '--wait-for-subscribers', '1', '--rate', '4'])
    assert ros_node.spin_until(lambda: 'waiting for 1 subscriber' in proc.output(), 20), \
        proc.output()
    got = []
    ros_node.create_subscription(String, '/bag_src/chatter', got.append, 100, raw=True)
    assert ros_node.spin_until(lambda: proc.proc.poll() is not None, 30), proc.output()
    assert ros_node.spin_until(drained(got), 10.0)
    assert proc.wait() == 0, proc.output()
    assert same_payloads(got, payloads), (len(got), proc.output())


def test_replay_wait_timeout_exits_1_naming_the_topics(ros_env, start_node, tmp_path):
    bag, *_ = write_replay_bag(tmp_path / 'src')
    proc = start_node('tetrabot', args=['replay', str(bag), '--wait-for-subscribers', '2',
                                        '--wait-timeout', '0.5', '-x', 'count$',
                                        '--remap', '/bag_src/chatter:=/bag_dst/chatter'])
    assert proc.wait(timeout=30) == 1, proc.output()
    assert 'no 2 subscriber(s) within 0.5 s on: /bag_dst/chatter' in proc.output()
    assert '/bag_src/count' not in proc.output().split('[ERROR]')[1]


@pytest.mark.slow
def test_replay_filters_end_and_qos_override(ros_env, ros_node, start_node, tmp_path):
    """-x and --exclude-topics drop topics, --playback-duration ends early, QoS as overridden."""
    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    qos_file = tmp_path / 'qos.yaml'
    qos_file.write_text('/bag_src/chatter:\n  history: keep_last\n  depth: 4\n'
                        '  reliability: reliable\n  durability: transient_local\n')
    got = []
    sub = ros_node.create_subscription(String, '/bag_src/chatter', got.append, 100, raw=True)
    duration = (times[4] - times[0]) / 1e9 + 0.01   # messages 0..4
    proc = start_node('tetrabot', args=[
        'replay', str(bag), '-e', '^/bag_src/', '-x', 'odd', '--exclude-topics',
        '/bag_src/count', '--playback-duration', str(duration), '--wait-for-subscribers',
        '--wait-timeout', '30', '--qos-profile-overrides-path', str(qos_file)])
    assert ros_node.spin_until(lambda: sub.get_publisher_count() > 0, 20), proc.output()
    (endpoint,) = ros_node.get_publishers_info_by_topic('/bag_src/chatter')
    # the bag recorded volatile; the history depth does not travel in discovery
    assert endpoint.qos_profile.durability == qos.DurabilityPolicy.TRANSIENT_LOCAL
    assert ros_node.spin_until(lambda: proc.proc.poll() is not None, 30), proc.output()
    assert ros_node.spin_until(drained(got), 10.0)
    assert proc.wait() == 0, proc.output()
    assert same_payloads(got, payloads[:5]), proc.output()
    assert ros_node.count_publishers('/bag_src/count') == 0
    assert 'Published 5 messages' in proc.output() and 'skipping' not in proc.output()


def call(ros_node, client, timeout=20.0):
    """Call a std_srvs/Trigger service; return the response."""
    from std_srvs.srv import Trigger

    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(Trigger.Request())
    assert ros_node.spin_until(future.done, timeout)
    return future.result()


def set_parameter(ros_node, name, value, timeout=20.0):
    """Set a double parameter of the player; return whether it was accepted."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    client = ros_node.create_client(SetParameters, '/tetrabot_player/set_parameters')
    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(
        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                        double_value=float(value)))]))
    assert ros_node.spin_until(future.done, timeout)
    return future.result().results[0].successful


@pytest.mark.slow
def test_replay_control_services_and_parameters(ros_env, ros_node, start_node, tmp_path):
    """~/play_next, ~/resume, ~/pause, ~/toggle_paused; parameters rate and seek."""
    from std_srvs.srv import Trigger

    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    got = []
    ros_node.create_subscription(String, '/bag_src/chatter', got.append, 100, raw=True)
    proc = start_node('tetrabot', args=['replay', str(bag), '--topics', '/bag_src/chatter',
                                        '--start-paused', '--wait-for-subscribers',
                                        '--wait-timeout', '30'])
    clients = {name: ros_node.create_client(Trigger, f'/tetrabot_player/{name}')
               for name in ('pause', 'resume', 'toggle_paused', 'play_next')}
    for _ in range(2):
        assert call(ros_node, clients['play_next']).success, proc.output()
    assert ros_node.spin_until(lambda: len(got) == 2, 20), proc.output()
    ros_node.spin_until(lambda: False, 0.5)   # a window in which nothing more may come
    assert same_payloads(got, payloads[:2])
    assert not set_parameter(ros_node, 'rate', -1.0)
    assert set_parameter(ros_node, 'rate', 20.0)
    assert set_parameter(ros_node, 'seek', (times[6] - T0) / 1e9)   # skip messages 2..5
    response = call(ros_node, clients['resume'])
    assert response.success and response.message == 'playing'
    assert not call(ros_node, clients['play_next']).success      # only while paused
    assert ros_node.spin_until(lambda: proc.proc.poll() is not None, 30), proc.output()
    assert ros_node.spin_until(drained(got), 10.0)
    assert proc.wait() == 0, proc.output()
    assert same_payloads(got, payloads[:2] + payloads[6:]), proc.output()
    assert 'seek to' in proc.output()


@pytest.mark.slow
def test_replay_pause_and_toggle_services_hold_playback(ros_env, ros_node, start_node,
                                                        tmp_path):
    from std_srvs.srv import Trigger

    bag, times, payloads, _ = write_replay_bag(tmp_path / 'src')
    got = []
    ros_node.create_subscription(String, '/bag_src/chatter', got.append, 100, raw=True)
    proc = start_node('tetrabot', args=['replay', str(bag), '--topics', '/bag_src/chatter',
                                        '--wait-for-subscribers', '--wait-timeout', '30'])
    pause = ros_node.create_client(Trigger, '/tetrabot_player/pause')
    toggle = ros_node.create_client(Trigger, '/tetrabot_player/toggle_paused')
    assert ros_node.spin_until(lambda: len(got) >= 1, 20), proc.output()
    assert call(ros_node, pause).message == 'paused'
    held = len(got)
    ros_node.spin_until(lambda: False, 1.0)   # the bag's gaps are <= 0.3 s: paused, none come
    assert len(got) == held < len(payloads) and proc.proc.poll() is None
    assert call(ros_node, toggle).message == 'playing'
    assert ros_node.spin_until(lambda: proc.proc.poll() is not None, 30), proc.output()
    assert ros_node.spin_until(drained(got), 10.0)
    assert same_payloads(got, payloads)


@pytest.mark.slow
def test_record_exclude_split_and_qos_override(ros_env, ros_node, start_node, tmp_path):
    out = tmp_path / 'rec'
    qos_file = tmp_path / 'qos.yaml'
    qos_file.write_text('/bag_test/kept:\n  history: keep_last\n  depth: 50\n'
                        '  reliability: best_effort\n')
    rec = start_node('tetrabot', args=['record', '-o', str(out), '-e', '^/bag_test/',
                                       '-x', 'dropped$', '--max-bag-duration', '0.5',
                                       '--qos-profile-overrides-path', str(qos_file)])
    kept = ros_node.create_publisher(Int32, '/bag_test/kept', 10)
    dropped = ros_node.create_publisher(Int32, '/bag_test/dropped', 10)
    wait_matched(ros_node, [kept])
    (endpoint,) = ros_node.get_subscriptions_info_by_topic('/bag_test/kept')
    assert endpoint.qos_profile.reliability == qos.ReliabilityPolicy.BEST_EFFORT
    for k in range(30):
        kept.publish(Int32(data=k))
        dropped.publish(Int32(data=-k))
        time.sleep(0.05)   # the stimulus: 1.5 s of 20 Hz traffic, across three files
    assert ros_node.spin_until(lambda: False, 0.3) is False   # let the last ones arrive
    rec.signal(signal.SIGINT)
    assert rec.wait(timeout=20) == 0, rec.output()
    info = read_metadata_yaml(out)
    assert len(info['relative_file_paths']) >= 3, info['relative_file_paths']
    assert dropped.get_subscription_count() == 0
    with AnyReader([out], default_typestore=TS) as bag:
        got = [bag.deserialize(raw, c.msgtype).data for c, _, raw in bag.messages()]
    assert got == sorted(got) and len(got) >= 25 and set(got) <= set(range(30))
