"""``tetrabot commission`` as the lab runs it: exit status, report files, Ctrl-C, bad options."""

import json
import signal
import subprocess
import time

from conftest import executable
import numpy as np
import pytest
from tetrabot_ros.hardware.mock import read_record

SHORT = ('--up-s', '0.6', '--down-s', '0.6', '--no-graph-check')


def run(*args, timeout=120):
    return subprocess.run([executable('tetrabot'), 'commission', *args], capture_output=True,
                          text=True, timeout=timeout)


def test_a_healthy_mock_passes_and_writes_every_file(tmp_path):
    res = run('--backend', 'mock', '--out', str(tmp_path), *SHORT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert 'PASSED' in res.stdout and 'stepping channel 11 (L4M3)' in res.stdout
    for name in ('commission.txt', 'commission.json', 'commission.csv', 'commission.png',
                 'channels.yaml', 'regulators.yaml'):
        assert (tmp_path / name).is_file(), name
    assert json.loads((tmp_path / 'commission.json').read_text())['passed']


def test_a_fault_exits_1_and_names_it(tmp_path):
    res = run('--out', str(tmp_path), '-p', 'mock.fault:=dead', '-p', 'mock.fault_channel:=3',
              *SHORT, '--up-s', '0.4', '--down-s', '0.4')
    assert res.returncode == 1
    assert 'channel 3 (L2M1): no response' in res.stdout


@pytest.mark.parametrize('args, words', [
    (('-p', 'mock.fault:=fire'), 'mock.fault must be one of'),
    (('-p', 'mock.fault:=dead', '-p', 'mock.fault_channel:=12'), 'channels are 0..11'),
    (('--step-bar', '3.5'), '--step-bar 3.5 is outside the pressure limits 0..3 bar'),
    (('-p', 'mock.tau:=0.1'), 'no pressure_driver parameter mock.tau'),
    (('-p', 'max_pressure_bar'), 'NAME:=VALUE'),
    (('--params-file', '/nonexistent.yaml'), 'cannot read parameter file'),
])
def test_bad_options_fail_at_start_saying_what_to_fix(tmp_path, args, words):
    res = run('--out', str(tmp_path), *args, *SHORT, timeout=60)
    assert res.returncode == 1 and words in res.stderr, res.stderr
    assert not (tmp_path / 'commission.txt').exists()


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_mid_run_leaves_every_channel_safe_and_closes_the_backend(tmp_path, sig):
    record = tmp_path / 'writes.csv'
    proc = subprocess.Popen(
        [executable('tetrabot'), 'commission', '--out', str(tmp_path), '-p',
         f'mock.record_path:={record}', *SHORT], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:
            if 'stepping channel 2' in line:
                break
        time.sleep(0.3)                     # channel 2 is on its way up
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert 'interrupted: every channel set to the safe pressure (0.5 bar)' in err
    writes = read_record(record)
    assert writes.closed and writes.pa[:-1, 2].max() > 0.6e5
    assert np.all(writes.pa[-1] == 0.5e5)
    assert not (tmp_path / 'commission.txt').exists()
