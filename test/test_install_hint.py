"""
Every "not installed" message names the install command of this interpreter (install_hint).

A virtualenv is told its pip with the package's extra; an externally managed Python
(PEP 668: a ROS 2 Jazzy lab PC) refuses pip, so it is told the rosdep line instead.
"""

import sys

import pytest
from tetrabot_ros import install_hint

#: (what is missing, the call that needs it, the extra named in a virtualenv).
CASES = ('can', 'bag', 'domain_coordinator')


def missing_message(what):
    """Return the message of the error raised when ``what`` does not import."""
    if what == 'can':
        from tetrabot_ros.hardware import BackendUnavailable, ChannelMap, create_backend
        with pytest.raises(BackendUnavailable) as err:
            create_backend('can', ChannelMap.default(), interface='virtual', channel='x')
    elif what == 'bag':
        from tetrabot_ros.bag import BagExtraMissing, require_extra
        with pytest.raises(BagExtraMissing) as err:
            require_extra('mcap')
    else:
        from tetrabot_ros.tools.domains import reserved_domain
        with pytest.raises(RuntimeError) as err:
            with reserved_domain():
                pass
    return str(err.value)


@pytest.fixture
def without(monkeypatch):
    """Make the named module fail to import."""
    def block(what):
        module = {'bag': 'mcap', 'can': 'can'}.get(what, what)
        monkeypatch.setitem(sys.modules, module, None)
    return block


@pytest.mark.parametrize('what', CASES)
def test_an_externally_managed_python_is_told_rosdep_not_pip(what, without, monkeypatch):
    monkeypatch.setattr(install_hint, 'externally_managed', lambda: True)
    without(what)
    text = missing_message(what)
    assert install_hint.ROSDEP_INSTALL in text, text
    assert 'pip install' not in text.replace('PIP_BREAK_SYSTEM_PACKAGES', ''), text


@pytest.mark.parametrize('what, extra', [('can', 'can'), ('bag', 'bag'),
                                         ('domain_coordinator', 'ros')])
def test_a_virtualenv_is_told_its_own_pip_with_the_extra(what, extra, without, monkeypatch):
    monkeypatch.setattr(install_hint, 'externally_managed', lambda: False)
    without(what)
    text = missing_message(what)
    assert f'`{sys.executable} -m pip install "tetrabot_ros[{extra}]"`' in text, text


def test_several_rosdep_keys_are_named():
    line = install_hint.rosdep_line(['python3-mcap-pip', 'python3-lz4'])
    assert 'rosdep keys python3-mcap-pip, python3-lz4' in line, line
