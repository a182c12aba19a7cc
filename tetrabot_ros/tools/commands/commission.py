"""
``tetrabot commission``: check all 12 pressure channels before the first gait.

With the robot resting and vented, steps each channel in turn (rest, step, rest
pressure) through the pressure driver's checks, the others held at rest, records the
commanded and measured pressure of all 12, and names what is miswired, dead, stuck,
slow, leaking or noisy. With --motion, an IMU topic is sampled too and each step's
motion compared with a healthy twin's, which catches swapped tubes. Writes a text
report, the 12 step responses on one page, a JSON result, the record and the measured
scaling and lag as parameter files into --out (docs/commissioning.md). Refuses to run
while a node publishes pressure commands; Ctrl-C at any point leaves every channel at
the safe pressure. Exit status 0: every channel passed, 1: faults found (or an error),
130: interrupted.
"""

import sys

from . import non_negative_float, positive_float

BACKENDS = ('nidaqmx', 'can', 'mock', 'sim')


def _assignment(text):
    """Return (name, value) of ``NAME:=VALUE``, the value typed as ROS types it."""
    from ...model.params import rcl_scalar

    name, sep, value = text.partition(':=')
    if not sep or not name:
        raise ValueError(f'-p takes NAME:=VALUE (as ros2 run), got {text!r}')
    return name, rcl_scalar(value)


def add_arguments(p):
    """Add the options of ``commission``."""
    p.add_argument('--backend', choices=BACKENDS,
                   help="regulator backend (default: the params files' backend, else mock)")
    p.add_argument('--params-file', action='append', default=[], metavar='YAML',
                   help="the pressure driver's params file (config/driver.yaml) and the "
                        "model's (pressure_max_bar, max_step_bar); repeatable, later wins")
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='a pressure_driver parameter, e.g. -p can.interface:=virtual')
    p.add_argument('--out', default='commission', metavar='DIR',
                   help='folder of the report files (default %(default)s)')
    p.add_argument('--rest-bar', type=non_negative_float, default=0.5,
                   help='rest pressure [bar] (default %(default)s)')
    p.add_argument('--step-bar', type=positive_float, default=1.0,
                   help='step pressure [bar] (default %(default)s)')
    p.add_argument('--settle-s', type=positive_float, default=1.0,
                   help='every channel at rest before the first step [s] (default %(default)s)')
    p.add_argument('--up-s', type=positive_float, default=2.0,
                   help='each step held [s] (default %(default)s)')
    p.add_argument('--down-s', type=positive_float, default=1.5,
                   help='back at rest after each step [s] (default %(default)s)')
    p.add_argument('--rate-hz', type=positive_float, default=50.0,
                   help='write and read rate [Hz] (default %(default)s)')
    p.add_argument('--command-topic', default='/pressure/command',
                   help='refuse to run while a node publishes here (default %(default)s)')
    p.add_argument('--graph-wait', type=non_negative_float, default=1.0,
                   help='DDS discovery wait of that check [s] (default %(default)s)')
    p.add_argument('--no-graph-check', action='store_true',
                   help='skip that check (no ROS graph can reach the regulators)')
    p.add_argument('--motion', action='store_true',
                   help="also sample the IMU (--imu-topic) and compare each step's motion "
                        "with a healthy twin's (needs rclpy and mujoco)")
    p.add_argument('--imu-topic', default='imu', help='the IMU topic (default %(default)s)')


def graph_publishers(topic, wait_s):
    """Return the nodes publishing on ``topic``, or None where rclpy is missing."""
    try:
        from ...ros.graph_check import topic_publishers
    except ImportError:
        return None
    return topic_publishers(topic, wait_s)


def motion_probe(args):
    """Return the ImuProbe of --imu-topic, or None without --motion; ValueError says why not."""
    if not args.motion:
        return None
    try:
        from ...ros.imu_probe import ImuProbe
        from ...sim.twin import import_mujoco

        import_mujoco()
    except ImportError as err:
        raise ValueError(f'--motion needs rclpy and mujoco: {err}') from None
    try:
        return ImuProbe(args.imu_topic, max(args.graph_wait, 3.0))
    except RuntimeError as err:
        raise ValueError(str(err)) from None


def check_graph(args):
    """Return 1 (refused, said why) if a node publishes on --command-topic, else None."""
    if args.no_graph_check:
        return None
    found = graph_publishers(args.command_topic, args.graph_wait)
    if found is None:
        print(f'warning: rclpy is not importable, so nobody checked that no node publishes '
              f'on {args.command_topic}: stop every gait before going on', file=sys.stderr)
    elif found:
        print(f'tetrabot commission: refused: {", ".join(found)} publishes on '
              f'{args.command_topic}; stop it (and the pressure driver) first',
              file=sys.stderr)
        return 1
    return None


def run(args):
    """Check the ROS graph, run the steps, write the report; return the exit status."""
    from ...signals import routed

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    with routed(interrupt):
        try:
            return _run(args)
        except KeyboardInterrupt:
            print('interrupted before any channel moved', file=sys.stderr)
            return 130


def _run(args):
    from ...hardware import BackendError, BackendUnavailable, create_backend
    from ...hardware.commission import Protocol
    from ...model.topology import channel_name
    from ..commission import commission, driver_setup

    try:
        overrides = dict(_assignment(text) for text in args.param)
        setup = driver_setup(args.params_file, overrides, args.backend)
        protocol = Protocol(args.rest_bar, args.step_bar, args.settle_s, args.up_s,
                            args.down_s, args.rate_hz)
        refused = check_graph(args)
        if refused:
            return refused
        probe = motion_probe(args)
    except BackendUnavailable as err:
        raise ValueError(str(err)) from None
    try:
        backend = create_backend(setup.backend, setup.channel_map, **setup.options)
    except BackendUnavailable as err:
        if probe:
            probe.close()
        raise ValueError(str(err)) from None

    def progress(k):
        print(f'stepping channel {k} ({channel_name(k)}) ...', flush=True)

    safe = setup.limits.safe_pa / 1e5
    print(f'commissioning on {setup.backend}: {protocol.duration_s:.0f} s, steps '
          f'{protocol.rest_bar:g} -> {protocol.step_bar:g} -> {protocol.rest_bar:g} bar',
          flush=True)
    try:
        ident, paths, run_s = commission(backend, setup, protocol, args.out,
                                         progress=progress, probe=probe and probe.up)
    except KeyboardInterrupt:
        print(f'interrupted: every channel set to the safe pressure ({safe:g} bar)',
              file=sys.stderr)
        return 130
    except BackendError as err:
        print(f'tetrabot commission: the backend failed ({err}); the safe pressure '
              f'({safe:g} bar) was written last if the link allowed', file=sys.stderr)
        return 1
    finally:
        backend.close()
        if probe:
            probe.close()
    print(open(paths[0]).read(), end='')
    print('wrote ' + ', '.join(str(p) for p in paths))
    return 1 if ident.findings else 0
