"""
Regression bags (test/data/make_regression_bags.py): offline exactly, live within tolerances.

* offline: ``run_offline(demo_joy)`` equals ``demo_expected`` within ACROSS_MACHINES,
  which shows every gait and the remap;
* the stored live run (``demo_live``, the demo graph over DDS) and a fresh live run of
  the nodes fed by ``tetrabot replay`` are within the tolerances of compare_live;
* perturbed parameters fail both comparisons;
* rosbags and mcap-ros2-support decode every message of every bag in test/data.
"""

import dataclasses
import json
from pathlib import Path
import subprocess

from conftest import CONFIG, executable
import numpy as np
import pytest
from tetrabot_ros.bag import open_bag
from tetrabot_ros.interfaces import STATE_NAMES
from tetrabot_ros.model.pressure import PA_PER_BAR
from tetrabot_ros.tools import offline

DATA = Path(__file__).resolve().parents[1] / 'data'
BAGS = ('demo_joy', 'demo_live', 'demo_expected')
NAMESPACE = '/tetrabot_demo'
#: (mode, orientation) segments of the bundled session (tetrabot_ros/data/demo_session.csv)
#: as recorded: its 2 s of stop at the start, every gait, the remap and the stop at the end.
SEGMENTS = [('stop', 0), ('forward', 0), ('turn_right', 0), ('backward', 0), ('stop', 0),
            ('stop', 1), ('forward', 1), ('turn_left', 1), ('stop', 1)]


@pytest.fixture(scope='module')
def config():
    return offline.OfflineConfig.graph(CONFIG)


@pytest.fixture(scope='module')
def joys():
    return offline.read_joy(DATA / 'demo_joy')


@pytest.fixture(scope='module')
def expected():
    return offline.read_outputs(DATA / 'demo_expected')


@pytest.fixture(scope='module')
def outputs(joys, config):
    return offline.run_offline(joys, config)


def perturbed(config, **model):
    return dataclasses.replace(config, model=dataclasses.replace(config.model, **model))


#: (rtol, atol) between a run here and ``demo_expected``, made on another machine. IEEE
#: arithmetic (+ - * / sqrt, clip) rounds alike everywhere; numpy's sin, cos, arctan2 pick
#: SIMD kernels by the CPU (AVX-512, AVX2, baseline) and differ by a few units in the last
#: place (ulp, 2.2e-16 relative). Nothing downstream amplifies them (rate limits and clips
#: are continuous), so a value is off by a few ulp of itself: rtol 1e-12 leaves a margin
#: of over 1000 (measured: 1.1e-15 on limb_states). The common-mode shift subtracts
#: pressures up to 3e5 Pa (ulp 5.8e-11 Pa), so a muscle near 0 Pa keeps their absolute
#: error: 1.6e-10 Pa measured with numpy held to its baseline kernels; atol 1e-8 Pa.
#: A real change (a gain 1e-6 off, an offset of 1e-9 bar = 1e-4 Pa) is far outside both.
ACROSS_MACHINES = (1e-12, 1e-8)


def test_offline_equals_the_stored_expectation(outputs, expected):
    assert offline.compare_outputs(outputs, expected, *ACROSS_MACHINES) == []
    assert len(outputs.ticks_ns) > 2000 and len(outputs.commands) > 1000


def test_offline_run_is_deterministic(joys, config, outputs):
    assert offline.compare_outputs(offline.run_offline(joys, config), outputs) == []


@pytest.mark.parametrize('change, why', [({'self_correct_direction': 'sideways'}, 'left or right'),
                                         ({'front_limb': 1}, 'front_limb must differ')])
def test_offline_refuses_the_generator_settings_the_node_refuses(joys, config, change, why):
    """Offline is the node's generator core: it ran 'sideways' as 'right' when it had a copy."""
    bad = dataclasses.replace(config, generator=dict(config.generator, **change))
    with pytest.raises(ValueError, match=why):
        offline.run_offline(joys[:10], bad)


def test_expectation_shows_every_gait_and_the_remap(expected, config):
    segs = offline.segments(expected)
    assert [(s.mode.value, s.orientation) for s in segs] == SEGMENTS
    # the session holds each moving gait for 3 s or more, stops for 1 s and more
    assert all(s.duration > 2.0 for s in segs if s.mode.value != 'stop')
    assert [s.duration > 0.9 for s in segs] == [True] * len(segs)   # the start is recorded
    # remap: requested (push switch) while stopped, so it switches at the next tick
    requested = expected.column('requested_orientation')
    assert sorted(set(requested)) == [0.0, 1.0] and np.all(np.diff(requested) >= 0)
    k = int(np.argmax(requested == 1.0))
    assert expected.column('orientation')[k] == 1.0 == expected.column('orientation')[-1]
    rho = expected.state[:, [STATE_NAMES.index('rho_' + r)
                             for r in ('body', 'front', 'left', 'right')]]
    assert not rho[k - 1:k + 1].any() and not expected.column('remapping').any()
    assert [json.loads(text)['index'] for _, text in expected.orientations] == [0, 1]
    steps = np.abs(np.diff(expected.pressure_pa, axis=0)).max() / PA_PER_BAR
    assert steps <= config.model.max_step_bar + 1e-12
    assert not expected.estops and not expected.column('estop').any()
    # steady parts of every gait, whose pressures are the model's steady state
    plateaus = offline.plateaus(expected)
    assert {c.mode.value for _, _, c in plateaus} == {
        'stop', 'forward', 'backward', 'turn_left', 'turn_right'}
    for a, b, command in plateaus:
        orientation = int(expected.column('orientation')[a])
        steady = offline.steady_pressures(config.model, command, orientation,
                                          expected.ticks_ns[a:b])
        rtol, atol = ACROSS_MACHINES
        assert np.allclose(steady, expected.pressure_pa[a:b], rtol=rtol, atol=atol)
    # at the end the gait is stopped: every muscle at the pre-pressure
    assert np.all(expected.pressure_pa[-1] == config.model.pressure_offset_bar * PA_PER_BAR)


def test_stored_live_run_is_within_tolerance(expected, config):
    live = offline.read_outputs(DATA / 'demo_live')
    assert offline.check_pairing(live, config.model) == []
    assert offline.compare_live(live, expected, config.model) == []


def test_ticks_pair_by_publish_time_when_topics_start_and_stop_apart(tmp_path, expected,
                                                                     config):
    """A recording whose topics begin and end on different steps, and lost a message."""
    from tetrabot_ros.bag import BagWriter

    source = open_bag(DATA / 'demo_expected')
    tick_topics = [f'{NAMESPACE}/{name}' for name in offline.TICK_TOPICS]
    by_topic = {t: list(source.messages(topics=[t])) for t in tick_topics}
    drop = {(tick_topics[0], 0), (tick_topics[1], len(expected.ticks_ns) - 1),
            (tick_topics[2], 1000)}   # pressure's first, limbs' last, one state mid-way
    with BagWriter(tmp_path / 'shifted') as bag:
        for t in tick_topics:
            info = source.topics[t]
            bag.add_topic(t, info.msg_type, qos_profiles=info.qos_profiles,
                          definition=info.definition)
        for order, t in enumerate(tick_topics):
            for i, m in enumerate(by_topic[t]):
                if (t, i) not in drop:   # received late and out of order, published in order
                    bag.write(t, m.data, m.log_time_ns + 5_000_000 * (2 - order),
                              m.log_time_ns + 1000 * order)
    shifted = offline.read_outputs(tmp_path / 'shifted', NAMESPACE)
    keep = np.setdiff1d(np.arange(len(expected.ticks_ns)), [0, 1000, len(expected.ticks_ns) - 1])
    assert np.array_equal(shifted.ticks_ns, expected.ticks_ns[keep])
    assert np.array_equal(shifted.pressure_pa, expected.pressure_pa[keep])
    assert np.array_equal(shifted.limbs, expected.limbs[keep])
    assert offline.check_pairing(shifted, config.model) == []


@pytest.mark.parametrize('change', [{'deadzone': 0.02}, {'rho_rate': 0.25},
                                    {'rho_rate': 0.18}, {'cog_shift_rho': 0.03},
                                    {'pressure_gain_bar_per_m': 81.0}])
def test_a_perturbation_fails_both_comparisons(joys, config, expected, change):
    changed = offline.run_offline(joys, perturbed(config, **change))
    assert offline.compare_outputs(changed, expected, *ACROSS_MACHINES)
    assert offline.compare_live(changed, expected, config.model)


@pytest.mark.parametrize('change', [{'max_step_bar': 0.05}, {'rho_rate': 0.2001},
                                    {'pressure_offset_bar': 0.5 + 1e-9},
                                    {'pressure_gain_bar_per_m': 80.0 * (1 + 1e-6)}])
def test_a_small_perturbation_fails_the_offline_comparison(joys, config, expected, change):
    changed = offline.run_offline(joys, perturbed(config, **change))
    assert offline.compare_outputs(changed, expected, *ACROSS_MACHINES)


def test_mapper_perturbation_fails(joys, config, expected):
    mapper = dict(config.mapper, remap_next_button=-1)      # the remap is lost
    changed = offline.run_offline(joys, dataclasses.replace(config, mapper=mapper))
    problems = offline.compare_live(changed, expected, config.model)
    assert problems and 'gait modes differ' in problems[0]


def test_cli_writes_the_expected_bag(tmp_path, expected):
    from tetrabot_ros.tools.cli import main

    assert main(['offline', str(DATA / 'demo_joy'), '-o', str(tmp_path / 'out')]) == 0
    written = offline.read_outputs(tmp_path / 'out', NAMESPACE)
    assert offline.compare_outputs(written, expected, *ACROSS_MACHINES) == []


def test_data_files_are_small():
    for name in BAGS:
        size = sum(f.stat().st_size for f in (DATA / name).iterdir())
        assert 0 < size < 1_000_000, name


@pytest.mark.parametrize('name', BAGS)
def test_independent_readers_decode_every_message(name):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores

    ours = open_bag(DATA / name)
    counts = {t: i.message_count for t, i in ours.topics.items()}
    assert sum(counts.values()) > 0
    store = get_typestore(Stores.ROS2_JAZZY)
    seen = {}
    with AnyReader([DATA / name], default_typestore=store) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            assert msg.__msgtype__ == connection.msgtype
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
    assert seen == {t: n for t, n in counts.items() if n}
    (mcap_file,) = (DATA / name).glob('*.mcap')
    seen = {}
    with open(mcap_file, 'rb') as stream:
        for _, channel, _, msg in make_reader(
                stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert msg is not None
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert seen == {t: n for t, n in counts.items() if n}


def test_pressure_message_is_the_nodes_layout():
    pytest.importorskip('rclpy')
    from mcap_ros2._dynamic import serialize_dynamic
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray
    from tetrabot_ros.bag import message_definition
    from tetrabot_ros.ros.messages import pressure_msg

    values = np.linspace(0.0, 3e5, 12)
    msg_type = 'std_msgs/msg/Float64MultiArray'
    encode = serialize_dynamic(msg_type, message_definition(msg_type)[1])[msg_type]
    ours = deserialize_message(encode(offline.pressure_message(values)), Float64MultiArray)
    assert ours == pressure_msg(values)
    assert ours != pressure_msg(values[::-1])


# --- live: the nodes over DDS, fed by tetrabot replay ----------------------------------------
LIVE_NS = '/regression'
RECORDED = ('gait/command', 'gait/state', 'pressure/command', 'limb_states', 'orientation',
            'estop', '/diagnostics')


def last_driver_status(bag):
    msgs = offline.read_messages(bag, ['/diagnostics']).get('/diagnostics', [])
    statuses = [s for _, m in msgs for s in m.status if s.name.startswith('pressure_driver')]
    assert statuses, 'no pressure_driver diagnostics recorded'
    return {kv.key: kv.value for kv in statuses[-1].values}


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.slow
def test_live_nodes_replayed_match_offline(start_node, ros_env, ros_node, tmp_path, expected,
                                           config):
    pytest.importorskip('rclpy')
    from sensor_msgs.msg import JointState
    from tetrabot_ros.tools import graph
    from tetrabot_ros.tools.graph.demo import write_overrides

    record_path = tmp_path / 'regulators.csv'
    overrides = tmp_path / 'overrides.yaml'
    write_overrides(overrides, tmp_path / 'unused.csv', record_path, None)
    bag = tmp_path / 'live'
    recorder = start_node('tetrabot', args=['record', '-o', str(bag), *[
        t if t.startswith('/') else f'{LIVE_NS}/{t}' for t in RECORDED]])
    nodes = []
    for exe in ('pressure_driver', 'gait_generator', 'joystick_mapper'):
        ros_args = ['-r', f'__ns:={LIVE_NS}']
        for f in graph.params_files(exe, CONFIG, daq_joystick=True) + [str(overrides)]:
            ros_args += ['--params-file', f]
        nodes.append(start_node(exe, *ros_args))
    for node, started in zip(nodes, ('safe', 'gait at', 'mapping')):
        assert ros_node.spin_until(lambda: started in node.output(), 30.0), node.output()
    # discovery: the recorder has subscribed to every recorded topic
    topics = [t if t.startswith('/') else f'{LIVE_NS}/{t}' for t in RECORDED]
    assert ros_node.spin_until(lambda: all(
        'tetrabot_recorder' in [i.node_name for i in ros_node.get_subscriptions_info_by_topic(t)]
        for t in topics), 30.0), recorder.output()
    states = []
    ros_node.create_subscription(JointState, f'{LIVE_NS}/gait/state',
                                 lambda m: states.append(dict(zip(m.name, m.position))), 10)
    replay = subprocess.run(
        [executable('tetrabot'), 'replay', str(DATA / 'demo_joy'), '--progress-bar', '0',
         '--wait-for-subscribers', '1', '--wait-timeout', '30',   # the mapper, matched
         '--disable-keyboard-controls', '--remap', f'{NAMESPACE}/joy:={LIVE_NS}/joy'],
        env=ros_env, capture_output=True, text=True, timeout=90)
    assert replay.returncode == 0, replay.stderr
    # joy goes stale: the gait ramps to stop (every radius zero)
    assert ros_node.spin_until(lambda: states and not any(
        v for name, v in states[-1].items() if name.startswith('rho_')), 30.0), states[-1:]
    for node in nodes:
        node.stop()
    recorder.stop()
    live = offline.read_outputs(bag, LIVE_NS)
    assert offline.check_pairing(live, config.model) == []
    assert offline.compare_live(live, expected, config.model) == []
    # the same check fails on a perturbed expectation
    changed = offline.run_offline(offline.read_joy(DATA / 'demo_joy'),
                                  perturbed(config, rho_rate=0.25))
    assert offline.compare_live(live, changed, config.model)
    # safety: nothing refused, stopped at the pre-pressure, the safe state written last
    status = last_driver_status(bag)
    assert status['commands refused'] == '0' and int(status['commands accepted']) > 2000
    assert np.all(live.pressure_pa[-1] == config.model.pressure_offset_bar * PA_PER_BAR)
    rows = [line for line in record_path.read_text().splitlines() if not line.startswith('#')]
    last = [float(v) for v in rows[-1].split(',')[1:]]
    driver = offline.node_parameters(graph.params_files('pressure_driver', CONFIG),
                                     'pressure_driver')
    assert last == [driver['safe_pressure_bar'] * PA_PER_BAR] * 12


def _without_ticks(outputs, drop):
    """Return ``outputs`` without the ticks in ``drop`` (a recorder that fell behind)."""
    keep = np.setdiff1d(np.arange(len(outputs.ticks_ns)), drop)
    return dataclasses.replace(outputs, ticks_ns=outputs.ticks_ns[keep],
                               pressure_pa=outputs.pressure_pa[keep],
                               limbs=outputs.limbs[keep], state=outputs.state[keep])


def test_the_step_limit_holds_per_tick_where_the_recording_lacks_ticks(expected, config):
    """Ticks a loaded recorder drops mid-ramp read as one big step (once: 1.1 bar, live)."""
    steps = np.abs(np.diff(expected.pressure_pa, axis=0)).max(axis=1) / PA_PER_BAR
    k = int(np.argmax(steps > 0.8 * config.model.max_step_bar))   # inside a fast ramp
    gap = _without_ticks(expected, np.arange(k, k + 11))
    assert np.abs(np.diff(gap.pressure_pa, axis=0)).max() / PA_PER_BAR > \
        config.model.max_step_bar                           # one step across the gap ...
    assert not [p for p in offline.compare_live(gap, expected, config.model)
                if 'pressure step' in p]                    # ... of 12 ticks: within the limit
    jump = dataclasses.replace(expected, pressure_pa=expected.pressure_pa.copy())
    jump.pressure_pa[k + 1:] += 0.5 * PA_PER_BAR            # a real jump in one tick
    assert [p for p in offline.compare_live(jump, expected, config.model)
            if 'pressure step' in p]
