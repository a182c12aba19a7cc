"""The sim backend's socket to the twin: answers, refusals, a hung or dead twin, start-up."""

import os
import threading

import numpy as np
import pytest

from tetrabot_ros.hardware import (BackendError, BackendUnavailable, ChannelMap, create_backend,
                                   LinkLost)
from tetrabot_ros.hardware.sim import FRAME, GET, SET, twin_address, TwinServer


class FakeTwin:
    """A TwinServer in a thread, holding setpoints up to 3 bar; ``going`` cleared hangs it."""

    def __init__(self, name):
        self.server = TwinServer(name)
        self.pressures = np.full(12, 0.5e5)
        self.kinds = []
        self.going = threading.Event()
        self.going.set()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _handle(self, kind, values):
        self.going.wait()
        self.kinds.append(kind)
        if kind == SET:
            if not (np.isfinite(values).all() and (values <= 3e5).all()):
                raise ValueError('out of range')
            self.pressures = values
        return self.pressures

    def _run(self):
        while not self.stop.is_set():
            self.server.serve_once(self._handle, timeout_s=0.02)

    def close(self):
        self.stop.set()
        self.going.set()
        self.thread.join()
        self.server.close()


@pytest.fixture
def twin_name():
    return f'tetrabot-test-twin-{os.getpid()}-{threading.get_ident()}'


@pytest.fixture
def twin(twin_name):
    fake = FakeTwin(twin_name)
    yield fake
    fake.close()


def backend(name, **options):
    return create_backend('sim', ChannelMap.default(), socket=name, **options)


def test_setpoints_reach_the_twin_and_its_pressures_come_back(twin, twin_name):
    b = backend(twin_name)
    target = np.linspace(0.5e5, 2.5e5, 12)
    b.write(target)
    assert twin.kinds[-1] == SET and np.array_equal(twin.pressures, target)
    assert np.array_equal(b.read(), target) and twin.kinds[-1] == GET
    b.close()


def test_a_refusal_is_a_write_error_not_a_link_loss(twin, twin_name):
    b = backend(twin_name)
    with pytest.raises(BackendError, match='refused') as err:
        b.write(np.full(12, 4e5))
    assert not isinstance(err.value, LinkLost)
    b.write(np.full(12, 1e5))           # the link is fine
    b.close()


def test_a_hung_twin_is_a_link_loss_after_the_timeout(twin, twin_name):
    b = backend(twin_name, timeout_s=0.2)
    twin.going.clear()
    with pytest.raises(LinkLost, match='did not answer within 0.2 s'):
        b.write(np.full(12, 1e5))
    twin.going.set()                    # its late answer is not taken for the next one
    b.write(np.full(12, 2e5))
    assert np.array_equal(b.read(), np.full(12, 2e5))
    b.close()


def test_a_dead_twin_is_a_link_loss_at_once(twin, twin_name):
    b = backend(twin_name, timeout_s=5.0)
    twin.close()
    with pytest.raises(LinkLost, match='the twin is gone'):
        b.write(np.full(12, 1e5))
    b.close()


def test_no_twin_at_start_up_says_what_to_start(twin_name):
    with pytest.raises(BackendUnavailable, match='no twin answers on @.*start it first'):
        backend(twin_name + '-none', connect_timeout_s=0.3)
    with pytest.raises(BackendUnavailable, match='sim.timeout_s must be a finite number > 0'):
        backend(twin_name, timeout_s=float('nan'))


def test_a_second_twin_on_the_same_socket_is_refused(twin, twin_name):
    with pytest.raises(BackendUnavailable, match='another twin running'):
        TwinServer(twin_name)


def test_the_default_socket_follows_the_domain_and_paths_are_files(monkeypatch, tmp_path):
    monkeypatch.setenv('ROS_DOMAIN_ID', '42')
    assert twin_address() == '\0tetrabot-twin-42'
    path = str(tmp_path / 'twin.sock')
    assert twin_address(path) == path
    server = TwinServer(path)
    assert os.path.exists(path)
    server.close()
    assert not os.path.exists(path)
    assert FRAME.size == 4 + 4 + 12 * 8
