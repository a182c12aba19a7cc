"""
The ``tetrabot`` command: one subcommand per module in ``SUBCOMMANDS``.

Each listed module defines ``register(subparsers)``, which adds its parser and
sets ``func`` (called with the parsed arguments; its return value is the exit
status). Modules are imported only to register, so keep their top level light.
"""

import argparse
import importlib
import sys

SUBCOMMANDS = (
    'tetrabot_ros.tools.gait_cli',
    'tetrabot_ros.tools.calibrate',
    'tetrabot_ros.ros.bag_cli',
    'tetrabot_ros.tools.demo',
    'tetrabot_ros.tools.offline_cli',
)


def build_parser():
    """Return the argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog='tetrabot', description='Soft tetrahedral robot: model, tools and demos.')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    for name in SUBCOMMANDS:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv=None):
    """Run the ``tetrabot`` command line and return its exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, 'func', None):
        parser.print_help()
        return 2
    try:
        return args.func(args) or 0
    except (ValueError, OSError) as err:
        print(f'tetrabot {args.command}: error: {err}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
