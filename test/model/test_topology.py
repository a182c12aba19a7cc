"""The robot's topology: limbs, muscles, channels and roles, defined once (model.topology)."""

from tetrabot_ros import interfaces
from tetrabot_ros.hardware import channels
from tetrabot_ros.model import kinematics, topology
from tetrabot_ros.model.topology import channel_index, channel_name, CHANNELS, LIMBS, MUSCLES
from tetrabot_ros.model.topology import ROLES
from tetrabot_ros.vision import camera_select


def test_channels_are_in_physical_order():
    assert (LIMBS, MUSCLES, CHANNELS) == (4, 3, 12)
    order = [channel_index(limb, muscle) for limb in range(1, 5) for muscle in range(1, 4)]
    assert order == list(range(CHANNELS))
    assert [channel_name(i) for i in (0, 2, 3, 11)] == ['L1M1', 'L1M3', 'L2M1', 'L4M3']


def test_roles_and_channels_have_one_definition():
    assert ROLES == ('body', 'front', 'left', 'right')
    assert interfaces.ROLES is ROLES
    assert getattr(camera_select, 'ROLES', ROLES) is ROLES
    assert not hasattr(kinematics, 'ROLES')
    for name in ('LIMBS', 'MUSCLES', 'CHANNELS', 'channel_index', 'channel_name'):
        assert getattr(channels, name) is getattr(topology, name)
