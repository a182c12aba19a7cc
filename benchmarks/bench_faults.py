"""
Fault injection: time to the safe state per fault, median and maximum over repeats.

Runs the cases of tetrabot_ros.tools.faults (the same ones test/tools/test_faults.py runs once)
on one teleop graph on the mock backend, ``--repeats`` times each, and prints a
Markdown table: fault, expected outcome, figure median / max (ms) and max /
command_timeout (config/driver.yaml). Exits 1 if a case shows a problem.

usage: bench_faults.py [--repeats 5] [--only TEXT ...]
"""

import argparse
import statistics
import sys
import tempfile
import time

from tetrabot_ros.tools import domains, faults


def main(argv=None):
    """Run the cases, print the table; return 1 if any run found a problem."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--only', nargs='+', default=[],
                        help='run the cases whose name contains one of these')
    args = parser.parse_args(argv)
    cases = [c for c in faults.CASES if not args.only or any(o in c.name for o in args.only)]
    results = {c.name: [] for c in cases}
    failed = []
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix='bench_faults_') as tmp, \
            domains.reserved_domain() as domain:
        g = faults.Graph(tmp, domains.loopback_env(domain))
        try:
            g.start_all()
            for repeat in range(args.repeats):
                for case in cases:
                    out = faults.run_case(g, case)
                    results[case.name].append(out)
                    strays = g.strays()
                    problems = out.problems + ([f'left running: {strays}'] if strays else [])
                    if problems:
                        failed.append((case.name, repeat, problems))
                    print(f'# {repeat + 1}/{args.repeats} {case.name}: {out.measure} '
                          f'{_ms(out.seconds)} ms {"; ".join(out.notes)}'
                          f'{"  PROBLEM " + "; ".join(problems) if problems else ""}',
                          file=sys.stderr, flush=True)
        finally:
            left = g.stop()
    if left:
        failed.append(('graph stop', None, [f'left running: {left}']))
    timeout = g.limits.command_timeout_s
    print(f'{args.repeats} repeats, command_timeout {timeout * 1e3:.0f} ms, '
          f'{time.monotonic() - started:.0f} s\n')
    print('| fault | expected outcome | measured | median / max (ms) | max / command_timeout |')
    print('|---|---|---|---|---|')
    for case in cases:
        runs = results[case.name]
        values = [o.seconds for o in runs if o.seconds is not None]
        figures = (f'{_ms(statistics.median(values))} / {_ms(max(values))}' if values else 'n/a')
        ratio = f'{max(values) / timeout:.2f}' if values else 'n/a'
        print(f'| {case.name} | {case.expected} | {runs[0].measure} | {figures} | {ratio} |')
    for name, repeat, problems in failed:
        print(f'PROBLEM {name} (repeat {repeat}): {"; ".join(problems)}')
    return 1 if failed else 0


def _ms(seconds):
    if seconds is None:
        return 'n/a'
    return f'{seconds * 1e3:.0f}' if seconds >= 0.01 else f'{seconds * 1e3:.2f}'


if __name__ == '__main__':
    sys.exit(main())
