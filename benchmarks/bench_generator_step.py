"""
The cost of one gait generator step (Generator.step), as the node calls it at 100 Hz.

Run: ``python benchmarks/bench_generator_step.py [--paced 300] [--hot 3000]``. For the
robot at rest, crawling forward at a fixed radius and with the radius changing every
tick (a moving stick: the IK of eq 8b runs each tick), prints the median time of a step
called in a tight loop (``hot``) and called once every 10 ms as the node does
(``paced``: caches gone cold between steps, what the node pays), and their ratio: how
much dearer the node's step is than a hot loop suggests (the baseline, same run).
"""

import argparse
import statistics
import time

import numpy as np
from tetrabot_ros.core.commands import TeleopCommand
from tetrabot_ros.core.generator import Generator, GeneratorConfig
from tetrabot_ros.interfaces import LIMB_STATE_NAMES, STATE_NAMES
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.params import load_params
from tetrabot_ros.ros.parameters import GAIT_GENERATOR

CASES = ('rest', 'fixed', 'moving')


def median_step_us(case, n, pause):
    """Return the median Generator.step time [us] of ``n`` steps, ``pause`` s apart."""
    g = Generator(load_params(), GeneratorConfig.from_parameters(
        {row.name: row.default for row in GAIT_GENERATOR}))
    into = (np.zeros(12), np.zeros(len(LIMB_STATE_NAMES)), np.zeros(len(STATE_NAMES)))
    t, times = 1.0, []
    for i in range(n + 100):          # the first second ramps up: not counted
        t += 0.01
        if case == 'fixed' and i % 20 == 0:
            g.offer(TeleopCommand(GaitCommand(Mode.FORWARD, 0.08, 0.1)), 'joy', t)
        elif case == 'moving':
            rho = 0.06 + 0.04 * np.sin(i / 13.0)
            g.offer(TeleopCommand(GaitCommand(Mode.FORWARD, rho, 0.1)), 'joy', t)
        if pause:
            time.sleep(pause)
        start = time.perf_counter()
        g.step(t, into)
        if i >= 100:
            times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e6


def main():
    """Print hot and paced medians of each case."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--paced', type=int, default=300, help='paced steps per case')
    parser.add_argument('--hot', type=int, default=3000, help='hot-loop steps per case')
    args = parser.parse_args()
    for case in CASES:
        hot = median_step_us(case, args.hot, 0.0)
        paced = median_step_us(case, args.paced, 0.01)
        print(f'{case:7s} hot {hot:6.1f} us   paced {paced:6.1f} us   paced / hot '
              f'{paced / hot:.1f}x', flush=True)


if __name__ == '__main__':
    main()
