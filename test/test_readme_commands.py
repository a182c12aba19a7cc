"""
The docs are executable: their commands run on the lab PC harness, against a graph.

The docs are the README and the pages of docs/, in that order (test/doctext.py: the
pages in toctree order, as the README's sections were before they moved there). Every
``ros2 ...``, ``tetrabot ...`` and node command line of their bash blocks runs in
the environment of test/labpc.py (a colcon install, the test's own domain). The node
commands start first, as one graph (with a mock joystick), and must still run, and
exit 0 on Ctrl-C, when the rest has run in the docs' order: short commands exit 0
within ``SHORT_S``; a recorder or a looping or paused replay exits 0 by itself or on
Ctrl-C after ``TIMED_S``. Commands the harness cannot run (hardware, the user's own
files, C++ packages) are listed in ``NOT_RUN`` with the reason; a listed one the
docs no longer have fails.
"""

import os
from pathlib import Path
import re
import shlex
import signal
import subprocess

from doctext import docs_text
import labpc
import pytest
from tetrabot_ros.tools.graph import processes

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
SHORT_S = 60.0      # a guard for a command that hangs, not a performance limit
UP_S = 30.0         # nodes: up (their first INFO line) within this
TIMED_S = 3.0       # how long a recorder or a looping replay runs before its Ctrl-C
FIRST_WORDS = ('ros2', 'tetrabot')
#: Not a command of the docs: the joystick of the test's graph.
JOYSTICK = 'daq_joystick --ros-args --params-file config/daq_joystick.yaml -p source:=mock'

#: Commands of the docs the harness does not run (start of the command line: reason).
NOT_RUN = {
    'ros2 launch tetrabot_ros teleop.launch.py namespace:=robot1 backend:=mock depth:=false':
        'joy:=true (the default) starts joy_node, the joy package is C++ (not in the '
        'harness); test/ros/test_teleop_launch.py runs this graph with daq_joystick:=true',
    'ros2 launch tetrabot_ros teleop.launch.py backend:=nidaqmx':
        'needs NI-DAQmx, the PCI-6704 and a gamepad (joy_node)',
    'ros2 launch tetrabot_ros teleop.launch.py joy:=false daq_joystick:=true backend:=nidaqmx':
        'needs NI-DAQmx and the PCI-6704',
    'pressure_driver --ros-args --params-file config/driver.yaml -p backend:=nidaqmx':
        'needs NI-DAQmx and the PCI-6704',
    'pressure_driver --ros-args --params-file config/driver.yaml -p backend:=can':
        'needs a CAN interface can0 (socketcan); the virtual bus is tested in '
        'test_teleop_launch.py',
    'daq_joystick --ros-args --params-file config/daq_joystick.yaml -p source:=nidaqmx':
        'needs NI-DAQmx and the PCI-6221',
    'tetrabot commission --backend nidaqmx': 'needs NI-DAQmx, the PCI-6704 and the monitor '
        'inputs; test/tools/test_commission_cli.py runs it on the mock',
    'ros2 run tetrabot_ros tetrabot commission --backend can': 'needs a CAN interface can0 '
        'and the regulator board; test/tools/test_commission.py runs it on the virtual bus',
    'ros2 run tetrabot_ros twin --ros-args -p fault:=swapped_tubes': 'a second, faulty twin '
        "beside the graph's; test/ros/test_commission_twin.py runs it with the next line",
    'tetrabot commission --backend sim --motion': 'needs the faulty twin of the line before; '
        'test/ros/test_commission_twin.py runs the pair',
    'tetrabot commission --no-graph-check -p mock.fault:=': 'names the injected fault and '
        'so exits 1 by design; test/tools/test_commission.py runs each fault',
    'tetrabot calibrate --camera 0': 'needs a stereo camera and a checkerboard',
    'tetrabot calibrate --images views/': "needs the user's checkerboard views",
    'stereo_camera --ros-args --params-file config/stereo.yaml -p left_calibration:=$HOME':
        "needs a stereo camera and the user's calibration",
    'stereo_camera --ros-args --params-file config/stereo.yaml -p video_file:=replay.avi':
        "needs the user's side-by-side video",
    'ros2 run tetrabot_ros operator_console --ros-args ... ':
        'elided (...: the line before it in full) and its $(openssl ...) token',
}


def _executables():
    """Return the console script names of setup.py (the node commands)."""
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"^\s*'(\w+) = tetrabot_ros\.", text, flags=re.MULTILINE))


def readme_commands(text, executables):
    """Return the command lines of the bash blocks of ``text`` that start with ours."""
    found = []
    for block in re.findall(r'^```bash\n(.*?)^```', text, flags=re.DOTALL | re.MULTILINE):
        for line in re.sub(r'\\\n\s*', ' ', block).splitlines():
            try:
                words = shlex.split(line, comments=True)
            except ValueError:
                continue
            if words and (words[0] in FIRST_WORDS or words[0] in executables):
                found.append(' '.join(re.sub(r'\s+#.*$', '', line).split()))
    return found


def kind(words):
    """
    Return how the command runs: 'node', 'timed' or 'short'.

    A node (or a launch) runs until stopped; 'timed' (a recorder, a looping or paused
    replay) runs ``TIMED_S``, then gets Ctrl-C.
    """
    if words[:2] == ['ros2', 'launch'] or '--ros-args' in words:
        return 'node'
    if words[:2] == ['tetrabot', 'record'] or (
            words[:2] == ['tetrabot', 'replay'] and {'-l', '--loop', '-p', '--start-paused'}
            & set(words)):
        return 'timed'
    return 'short'


def _node_name(words):
    """Return the node a node command starts (its executable's name), '' for a launch."""
    if words[:2] == ['ros2', 'launch']:
        return ''
    return words[3] if words[:2] == ['ros2', 'run'] else words[0]


def _not_run(command):
    return next((key for key in NOT_RUN if command.startswith(key)), None)


def test_extraction_finds_the_commands_of_a_block():
    text = ('```bash\nros2 param set /g top_limb 4   # remap\n'
            'pressure_driver --ros-args \\\n    -p backend:=mock\nrviz2 -d x\n```\n'
            '```python\ntetrabot = 1\n```\n')
    assert readme_commands(text, {'pressure_driver'}) == [
        'ros2 param set /g top_limb 4', 'pressure_driver --ros-args -p backend:=mock']


def test_every_not_run_entry_is_still_in_the_docs():
    commands = readme_commands(docs_text(), _executables())
    stale = [key for key in NOT_RUN if not any(c.startswith(key) for c in commands)]
    assert not stale, f'NOT_RUN lists commands the docs no longer have: {stale}'


@pytest.fixture
def lab(tmp_path_factory, ros_env):
    """Yield the lab environment on the test's domain; nothing of it left running after."""
    ws = labpc.workspace(tmp_path_factory)
    env = labpc.lab_env(ws, ros_env)
    try:
        yield env
    finally:
        labpc.stop_daemon(env)
        assert processes.wait_for(lambda: not labpc.leftovers(env), 10), labpc.leftovers(env)


def _stop(command, proc, log, failures, may_end=False):
    """
    Ctrl-C ``proc``, which must still run (or, ``may_end``, have exited 0).

    What went wrong goes to ``failures``.
    """
    text = f'{Path(log).read_text(errors="replace")[-3000:]}'
    if may_end and proc.poll() == 0:
        return
    if proc.poll() is not None:
        failures.append(f'{command}: exited {proc.returncode} while it should run:\n{text}')
        return
    os.killpg(proc.pid, signal.SIGINT)   # a terminal's Ctrl-C: the whole process group
    try:
        code = proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        code = 'no exit 10 s after SIGINT'
        os.killpg(proc.pid, signal.SIGKILL)
    if code != 0:
        failures.append(f'{command}: Ctrl-C gave {code}:\n{text}')


def test_every_command_of_the_docs_runs(lab, tmp_path):
    commands = [c for c in readme_commands(docs_text(), _executables())
                if not _not_run(c)]
    assert len(commands) >= 5, commands
    env = dict(lab, HOME=str(tmp_path))    # nothing of ours in the user's home
    cwd = tmp_path / 'work'
    cwd.mkdir()
    (cwd / 'config').symlink_to(ROOT / 'config')   # the docs' relative config/ paths
    failures = []
    with processes.Children(timeout=10) as children:
        def start(i, command):
            log = tmp_path / f'{i}.log'
            argv = ['bash', '-c', f'cd {shlex.quote(str(cwd))} && exec {command}']
            return children.start(command, argv, log=log, env=env), log

        # The graph first: every node command of the docs, up before the rest runs.
        nodes = [(c, *start(i, c)) for i, c in enumerate(commands)
                 if kind(shlex.split(c)) == 'node']
        # A joystick for the graph, so the recorder and the replays have joy messages.
        nodes.append((JOYSTICK, *start(len(commands), JOYSTICK)))
        names = {'/' + _node_name(shlex.split(c)) for c, _, _ in nodes} - {'/'}
        processes.wait_for(lambda: names <= labpc.node_list(env)
                           or any(p.poll() is not None for _, p, _ in nodes), UP_S)
        for i, command in enumerate(commands):
            how = kind(shlex.split(command))
            if how == 'timed':
                out = re.search(r'(?:-o|--output) (\S+)', command)
                if out and (cwd / out.group(1)).exists():   # the docs reuse run1
                    command = command.replace(out.group(0), f'{out.group(0)}.{i}')
                proc, log = start(i, command)
                processes.wait_for(lambda: proc.poll() is not None, TIMED_S)
                _stop(command, proc, log, failures, may_end=True)
            elif how == 'short':
                try:
                    proc = labpc.until_discovered(lambda: subprocess.run(
                        ['bash', '-c', command], env=env, cwd=cwd, capture_output=True,
                        text=True, timeout=SHORT_S, stdin=subprocess.DEVNULL))
                except subprocess.TimeoutExpired:
                    failures.append(f'{command}: still running after {SHORT_S:.0f} s')
                    continue
                if proc.returncode != 0:
                    failures.append(f'{command}: exit {proc.returncode}\n{proc.stdout}\n'
                                    f'{proc.stderr}')
        for command, proc, log in nodes:
            _stop(command, proc, log, failures)
    assert not failures, '\n\n'.join(failures)


if __name__ == '__main__':  # print what the test runs
    for c in readme_commands(docs_text(), _executables()):
        print('not run' if _not_run(c) else kind(shlex.split(c)), c)
