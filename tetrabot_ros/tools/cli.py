"""
The ``tetrabot`` command: one subcommand per module of :mod:`tetrabot_ros.tools.commands`.

Every subcommand module follows one convention:

- its docstring starts with the line "``tetrabot NAME``: what it does."; that is the
  subcommand's help in ``tetrabot --help``, the paragraphs after it its description;
- ``add_arguments(parser)`` adds its options;
- ``run(args)`` does the work and returns the exit status.

The modules are imported to build the parser, so their top level imports nothing
heavy (no rclpy, numpy, OpenCV): ``--help`` works without ROS. What ``run`` needs it
imports itself; the ROS side lives in :mod:`tetrabot_ros.ros`.
"""

import argparse
import importlib
import sys

#: The subcommands, in the order ``tetrabot --help`` lists them.
SUBCOMMANDS = ('commission', 'demo', 'gait', 'offline', 'record', 'replay', 'calibrate', 'twin',
               'tune')


def describe(module):
    """Return (help, description) of a subcommand module, from its docstring."""
    summary, _, details = module.__doc__.strip().partition('\n\n')
    summary = ' '.join(summary.split()).partition(': ')[2].rstrip('.')
    return summary, ' '.join(details.split()) or summary


def build_parser():
    """Return the argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog='tetrabot', description='Soft tetrahedral robot: model, tools and demos.')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    for name in SUBCOMMANDS:
        module = importlib.import_module(f'{__package__}.commands.{name}')
        summary, description = describe(module)
        sub = subparsers.add_parser(name, help=summary, description=description)
        module.add_arguments(sub)
        sub.set_defaults(func=module.run)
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
