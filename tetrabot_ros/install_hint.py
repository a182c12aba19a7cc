"""
The one line that installs a missing optional Python package, for this interpreter.

Where pip may install (a virtualenv, or a Python without a PEP 668 marker) that is
pip with the package's extra from setup.py. An externally managed Python (PEP 668:
Ubuntu 24.04's, which ROS 2 Jazzy from apt runs on) refuses pip, so there it is
rosdep with the key from package.xml, and the setting rosdep's pip installer needs
there (README, "On a ROS 2 Jazzy lab PC (apt)").
"""

import os
import sys
import sysconfig

ROSDEP_INSTALL = 'PIP_BREAK_SYSTEM_PACKAGES=1 rosdep install --from-paths src --ignore-src -y'


def externally_managed():
    """Return whether pip refuses to install into this interpreter (PEP 668)."""
    if sys.prefix != sys.base_prefix:  # a virtualenv ignores the marker
        return False
    stdlib = sysconfig.get_path('stdlib', sysconfig.get_default_scheme())
    return os.path.isfile(os.path.join(stdlib, 'EXTERNALLY-MANAGED'))


def rosdep_line(rosdep_keys):
    """Return the rosdep command that installs ``rosdep_keys`` (package.xml's keys)."""
    keys = list(rosdep_keys)
    named = f'rosdep key{"s" if len(keys) > 1 else ""} {", ".join(keys)}'
    return (f'`{ROSDEP_INSTALL}` in the colcon workspace ({named}; '
            f'README, "On a ROS 2 Jazzy lab PC (apt)")')


def install_line(extra, *rosdep_keys):
    """
    Return the command that installs ``tetrabot_ros[extra]`` for this interpreter.

    ``rosdep_keys``: the package.xml keys of what the extra installs, named where pip
    is refused. Every "not installed" message of the package ends with this line.
    """
    if externally_managed():
        return rosdep_line(rosdep_keys)
    return f'`{sys.executable} -m pip install "tetrabot_ros[{extra}]"`'
