"""
What a test needs beyond ``./run install``, and what it says when that is missing.

A newcomer's ``./run test`` has the package, the ROS 2 wheels and the test tools; some
tests need more: the ROS CLI and launch (a Jazzy lab PC, or the lab-PC test harness
installed into the virtualenv), or a headless browser. Where it is missing such a test
skips with one line that says what and how to get it, and ``./run test`` lists these
at its end (conftest.py). CI sets ``TETRABOT_REQUIRE_<KIND>=1`` (``.ci/run``), which
turns the skip into a failure: CI never passes by skipping.
"""

import os

import pytest

#: kind -> how to get what the tests of that kind need.
HOW = {
    'ROS': ('run on a Jazzy lab PC (source /opt/ros/jazzy/setup.bash), or ./run install '
            'with the lab-PC test harness beside the checkout'),
    'BROWSER': 'sudo apt-get install chromium chromium-driver',
}


def required(kind):
    """Return whether CI asks for ``kind`` (``TETRABOT_REQUIRE_<kind>=1``)."""
    return os.environ.get(f'TETRABOT_REQUIRE_{kind}') == '1'


def missing(kind, what, how=None):
    """Skip: "needs ``what``: ``how``" (HOW[kind]); fail where ``TETRABOT_REQUIRE_<kind>=1``."""
    text = f'needs {what}: {how or HOW[kind]}'
    if required(kind):
        pytest.fail(f'TETRABOT_REQUIRE_{kind}=1 but this test {text}', pytrace=False)
    pytest.skip(text)
