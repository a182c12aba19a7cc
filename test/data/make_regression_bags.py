"""
Make the regression bags in test/data from a run of ``tetrabot demo --no-depth``.

Usage: .venv/bin/python test/data/make_regression_bags.py [--demo DIR] [--out test/data]

Runs the demo (the teleop graph on the mock backend: ``--backend mock`` where the demo
has the option; daq_joystick playing the bundled session: every gait and a topple
remap, recorded with ``tetrabot record``) unless ``--demo`` names the output folder of
an earlier run, then writes, with our BagWriter:

* ``demo_joy``: the recorded ``joy`` inputs (CDR as received, log times kept);
* ``demo_live``: the graph's recorded outputs (gait/command, gait/state,
  pressure/command, limb_states, orientation, estop, /diagnostics);
* ``demo_expected``: ``tetrabot offline`` of demo_joy with the graph's params files.
"""

import argparse
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

import numpy as np
from tetrabot_ros.bag import BagWriter, open_bag
from tetrabot_ros.tools import offline

HERE = Path(__file__).resolve().parent
LIVE = ('gait/command', 'gait/state', 'pressure/command', 'limb_states', 'orientation',
        'estop', '/diagnostics')


def copy_topics(source, target, wanted):
    """Copy the topics ``wanted`` (full names) of bag ``source`` into a new bag ``target``."""
    reader = open_bag(source)
    with BagWriter(target) as bag:
        for name in wanted:
            info = reader.topics[name]
            bag.add_topic(name, info.msg_type, qos_profiles=info.qos_profiles,
                          type_hash=info.type_hash, definition=info.definition,
                          definition_encoding=info.definition_encoding)
        for topic, _, data, log_ns, publish_ns in reader.messages(topics=list(wanted)):
            bag.write(topic, data, log_ns, publish_ns)
    if reader.problems:
        raise SystemExit(f'{source}: {reader.problems}')


def check_joy_recorded_from_start(bag, joy, command):
    """
    Refuse a run whose recorder missed the session's first joy messages.

    The recorder subscribes ``joy`` once it has discovered the joystick's publisher; a
    late discovery (seen here: up to 3 s, the DDS participant announcement period) loses
    the opening stop, and the bags would not hold the session's start. The mapper's first
    ``gait/command`` answers the first joy, so a recorded joy must come before it.
    """
    first = {}
    for message in open_bag(bag).messages(topics=[joy, command]):
        first.setdefault(message.topic, message.log_time_ns)
        if len(first) == 2:
            break
    if first.get(joy, 0) > first.get(command, 0):
        late = (first[joy] - first[command]) / 1e9
        raise SystemExit(f'{bag}: the recorder subscribed {joy} {late:.2f} s after the mapper '
                         'answered it, so the session start is not recorded; run again')


def main(argv=None):
    """Make the bags; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--demo', help='output folder of an earlier tetrabot demo run')
    parser.add_argument('--out', default=str(HERE), help='where to write (default %(default)s)')
    args = parser.parse_args(argv)
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        demo = Path(args.demo) if args.demo else Path(tmp) / 'demo'
        if not args.demo:
            tetrabot = Path(sys.executable).parent / 'tetrabot'
            usage = subprocess.run([str(tetrabot), 'demo', '--help'], check=True,
                                   capture_output=True, text=True).stdout
            backend = ['--backend', 'mock'] if '--backend' in usage else []
            subprocess.run([str(tetrabot), 'demo', '--no-depth', *backend, '--out', str(demo)],
                           check=True)
        recorded = demo / 'bag'
        joy = offline.joy_topic(recorded)
        namespace = joy.rpartition('/')[0]
        check_joy_recorded_from_start(recorded, joy, f'{namespace}/gait/command')
        for name in ('demo_joy', 'demo_live', 'demo_expected'):
            shutil.rmtree(out / name, ignore_errors=True)
        copy_topics(recorded, out / 'demo_joy', [joy])
        copy_topics(recorded, out / 'demo_live',
                    [t if t.startswith('/') else f'{namespace}/{t}' for t in LIVE])
    outputs = offline.run_offline(offline.read_joy(out / 'demo_joy'),
                                  offline.OfflineConfig.graph())
    offline.write_outputs(outputs, out / 'demo_expected', namespace,
                          custom_data={'numpy': np.__version__})
    for name in ('demo_joy', 'demo_live', 'demo_expected'):
        size = sum(f.stat().st_size for f in (out / name).iterdir())
        print(f'{out / name}: {size / 1024:.0f} KiB')
    return 0


if __name__ == '__main__':
    sys.exit(main())
