"""
``tetrabot offline``: run a bag of joy inputs through the model, write the outputs.

A bag's joystick inputs through the teleop core and the gait, without DDS: writes
what joystick_mapper and gait_generator would publish (see
:mod:`tetrabot_ros.tools.offline`) to a new bag, deterministically.
"""


def add_arguments(p):
    """Add the options of ``offline``."""
    p.add_argument('input', metavar='INPUT_BAG', help='bag with one sensor_msgs/Joy topic')
    p.add_argument('-o', '--output', required=True, metavar='OUTPUT_BAG',
                   help='new bag directory (or NAME.mcap) for the outputs')
    p.add_argument('--config', action='append', default=[], metavar='FILE',
                   help="params file loaded after the graph's own (tetrabot.yaml, "
                   'teleop.yaml, daq_console.yaml); repeatable')
    p.add_argument('--no-daq-console', action='store_true',
                   help='leave out config/daq_console.yaml (a gamepad, not the DAQ console)')
    p.add_argument('--topic', help='the Joy topic (default: the only one)')
    p.add_argument('--namespace', help='namespace of the output topics (default: the Joy '
                   "topic's)")
    p.add_argument('--ticks-from', metavar='BAG',
                   help='step at the gait/state stamps of this bag (a live recording) '
                   'instead of every tick from the first input')
    p.add_argument('--tail', type=float, default=1.0,
                   help='seconds stepped after the last input (default %(default)s)')


def run(args):
    """Run the offline mode; return the exit status."""
    from .. import offline
    from ...bag import require_extra

    require_extra()  # reads any bag, decodes with mcap-ros2-support, writes zstd

    config = offline.OfflineConfig.graph(extra_files=args.config,
                                         daq_joystick=not args.no_daq_console)
    topic = args.topic or offline.joy_topic(args.input)
    joys = offline.read_joy(args.input, topic)
    ticks = offline.read_outputs(args.ticks_from).ticks_ns if args.ticks_from else None
    outputs = offline.run_offline(joys, config, ticks_ns=ticks, tail=args.tail)
    namespace = args.namespace if args.namespace is not None else topic.rpartition('/')[0]
    offline.write_outputs(outputs, args.output, namespace)
    modes = ', '.join(f'{m} {d:.1f} s' for m, _, d in offline.mode_sequence(outputs))
    print(f'{len(joys)} joy messages, {len(outputs.ticks_ns)} ticks -> {args.output}\n'
          f'gait modes: {modes}; orientations: '
          f'{[int(o) for o in sorted(set(outputs.column("orientation")))]}')
    return 0
