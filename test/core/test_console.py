"""The operator console's pure rules: access, page input, the drive lock, the state shape."""

import json
import math

import pytest
from tetrabot_ros.core import console


@pytest.mark.parametrize('host, needs', [('127.0.0.1', False), ('127.0.0.5', False),
                                         ('::1', False), ('localhost', False),
                                         ('0.0.0.0', True), ('192.168.1.20', True),
                                         ('lab-pc', True), ('::', True)])
def test_only_loopback_serves_without_a_token(host, needs):
    assert console.needs_token(host) is needs


def test_token_check():
    assert console.token_ok('', None)
    assert console.token_ok('s3cret', 's3cret')
    assert not console.token_ok('s3cret', None)
    assert not console.token_ok('s3cret', 's3cre')
    assert not console.token_ok('s3cret', '')


def test_origin_must_be_the_pages_own():
    assert console.origin_ok('http://127.0.0.1:8080', '127.0.0.1:8080')
    assert console.origin_ok(None, '127.0.0.1:8080')     # not a browser: the token decides
    assert not console.origin_ok('http://evil.example', '127.0.0.1:8080')
    assert not console.origin_ok('http://127.0.0.1:9999', '127.0.0.1:8080')
    assert not console.origin_ok('null', '127.0.0.1:8080')


def test_stick_and_buttons_parse():
    assert console.parse_input('{"type": "stick", "x": 0.5, "y": -1, "deadman": true}') == \
        console.Stick(0.5, -1.0, True)
    assert console.parse_input('{"type": "button", "name": "top_limb_4"}') == \
        console.Press('top_limb_4')


@pytest.mark.parametrize('text, reason', [
    ('{"type": "stick", "x": 1.5, "y": 0}', 'axis'),
    ('{"type": "stick", "x": NaN, "y": 0}', 'axis'),
    ('{"type": "stick", "x": Infinity, "y": 0}', 'axis'),
    ('{"type": "stick", "x": "0.1", "y": 0}', 'axis'),
    ('{"type": "stick", "x": true, "y": 0}', 'axis'),
    ('{"type": "stick", "x": 0, "y": 0, "deadman": 1}', 'stick'),
    ('{"type": "button", "name": "launch_missiles"}', 'button'),
    ('{"type": "hello"}', 'type'),
    ('[1, 2]', 'json'),
    ('not json', 'json'),
    ('{"type": "stick", "pad": "' + 'x' * 600 + '"}', 'size'),
])
def test_bad_input_is_refused_by_reason(text, reason):
    gate = console.InputGate()
    with pytest.raises(console.BadInput) as err:
        gate.accept(text, 0.0)
    assert err.value.reason == reason
    assert gate.refused == {reason: 1}


def test_rate_limit_refuses_a_flood_and_recovers():
    gate = console.InputGate(rate=10.0, burst=5)
    ok = '{"type": "stick", "x": 0, "y": 0}'
    for _ in range(5):
        gate.accept(ok, 0.0)
    with pytest.raises(console.BadInput, match='rate'):
        gate.accept(ok, 0.0)
    assert gate.refused['rate'] == 1
    gate.accept(ok, 0.2)    # 0.2 s at 10/s: two more allowed


def test_one_driver_at_a_time_handed_over_explicitly():
    lock = console.DriveLock()
    assert lock.join('a') and not lock.join('b')
    assert lock.drives('a') and not lock.drives('b')
    assert lock.take('b') == 'a'
    assert lock.drives('b') and not lock.drives('a')
    assert lock.leave('b') and lock.driver is None
    assert not lock.drives('a')           # a viewer does not inherit the lock
    assert lock.join('c')                 # a new page while nobody drives: it drives


def test_joy_layout_follows_the_mappers_indices():
    axes, buttons = console.joy_arrays(console.Stick(0.5, 0.8, True), 0, 1, 4)
    assert axes == [-0.5, 0.8] and buttons == [0, 0, 0, 0, 1]    # Joy: +1 is left
    axes, buttons = console.joy_arrays(console.Stick(0.5, 0.8, False), 3, 2, 0)
    assert axes == [0.0] * 4 and buttons == [0]                  # no deadman: nothing moves
    axes, buttons = console.joy_arrays(console.Stick(0.5, 0.8, True), 0, 1, -1)
    assert buttons == []
    axes, buttons = console.joy_arrays(console.Stick(0.5, 0.8, True), 0, 1, 4, 8)
    assert buttons == [0, 0, 0, 0, 1, 0, 0, 0]   # every button the mapper assigns is there


def test_state_message_shape():
    gait = {'mode': 1.0, 'orientation': 5.0, 'rho_body': 0.0, 'rho_front': 0.0,
            'rho_left': 0.05, 'rho_right': 0.06, 'remapping': 1.0, 'self_correcting': 0.0,
            'saturated': 2.0, 'limited': 0.0}
    text = console.state_message(
        gait=gait, orientation={'index': 5, 'top_limb': 4, 'front_limb': 2},
        commanded=[1.5e5] * 12, measured=[float('nan')] + [1e5] * 11, limits_bar=(0.0, 3.0),
        diagnostics=(2, 'pressure_driver: regulators', 'e-stop latched'),
        obstacle=(math.inf, 0.25), driving=True, clients=2, refused={'axis': 1})
    state = json.loads(text)
    assert state['gait']['mode'] == 'forward' and state['gait']['orientation'] == 5
    assert state['gait']['rho']['left'] == 0.05 and state['gait']['remapping'] is True
    assert state['pressures']['commanded_bar'] == [1.5] * 12
    assert state['pressures']['measured_bar'][0] is None
    assert state['diagnostics'] == {'level': 'ERROR', 'name': 'pressure_driver: regulators',
                                    'message': 'e-stop latched'}
    assert state['obstacle'] == {'range_m': None, 'age_s': 0.25}
    assert state['driving'] and state['clients'] == 2 and state['refused'] == {'axis': 1}
    empty = json.loads(console.state_message())
    assert empty['gait'] is None and empty['pressures']['commanded_bar'] is None
