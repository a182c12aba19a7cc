"""
The ``tetrabot`` subcommands, one module each (the convention: :mod:`tetrabot_ros.tools.cli`).

Argument types shared by several subcommands are here.
"""

import argparse


def positive_float(text):
    """Return ``text`` as a float > 0 (an argparse type)."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f'{text} is not a positive number')
    return value


def positive_int(text):
    """Return ``text`` as an integer >= 1 (an argparse type)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'{text} is not an integer >= 1')
    return value


def non_negative_float(text):
    """Return ``text`` as a float >= 0 (an argparse type)."""
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f'{text} is negative')
    return value


def regex(text):
    """Return ``text`` if it compiles as a regular expression (an argparse type)."""
    import re

    try:
        re.compile(text)
    except re.error as err:
        raise argparse.ArgumentTypeError(f'{text!r} is not a valid regular expression: {err}')
    return text


def scheduler_address(text):
    """Return ``text`` if it is a Dask scheduler's address and distributed is installed."""
    from ...sim.executors import import_distributed

    if '://' not in text or not text.split('://', 1)[1]:
        raise argparse.ArgumentTypeError(f'{text!r} is not a scheduler address: give '
                                         'PROTOCOL://HOST:PORT, e.g. tcp://10.0.0.5:8786')
    try:
        import_distributed()
    except ImportError as err:
        raise argparse.ArgumentTypeError(str(err))
    return text


def add_scheduler_argument(parser, what):
    """Add ``--scheduler``: ``what`` (e.g. 'the runs') go to that Dask scheduler's workers."""
    parser.add_argument('--scheduler', type=scheduler_address, metavar='tcp://HOST:PORT',
                        help=f'run {what} on the workers of this Dask scheduler (`dask '
                             'scheduler`; docs/twin_study.md, "On a cluster") instead of '
                             '--jobs local processes; the results are the same')


#: The gait modes as ``--mode`` takes them (the values of model.gait.Mode).
MODES = ('forward', 'backward', 'turn_left', 'turn_right', 'stop')


def add_gait_command(parser, rho):
    """Add ``--mode``, ``--rho``, ``--rho-left`` and ``--rho-right`` (default radius ``rho``)."""
    parser.add_argument('--mode', choices=MODES, default='forward', help='gait mode')
    parser.add_argument('--rho', type=float, default=rho,
                        help=f'gait circle radius of every moving limb [m] (default {rho:g})')
    parser.add_argument('--rho-left', type=float,
                        help='rho3, left limb [m] (turn while moving)')
    parser.add_argument('--rho-right', type=float,
                        help='rho4, right limb [m] (turn while moving)')
