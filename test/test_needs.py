"""A test that needs what only CI has: skipped and listed at the end here, failed in CI."""

import os
from pathlib import Path
import subprocess
import sys

HERE = Path(__file__).resolve().parent

NEEDY = """
import needs

def test_needs_the_ros_cli():
    needs.missing('ROS', 'the ROS CLI and launch (ros2cli)')

def test_needs_a_browser():
    needs.missing('BROWSER', 'a headless browser (chromium)')

def test_needs_nothing():
    pass
"""


def run_suite(tmp_path, **require):
    """Run NEEDY under our conftest (its summary) with ``TETRABOT_REQUIRE_<kind>`` as given."""
    (tmp_path / 'test_needy.py').write_text(NEEDY)
    env = {k: v for k, v in os.environ.items() if not k.startswith('TETRABOT_REQUIRE_')}
    env.update({f'TETRABOT_REQUIRE_{kind}': value for kind, value in require.items()})
    env['PYTHONPATH'] = os.pathsep.join([str(HERE), env.get('PYTHONPATH', '')])
    return subprocess.run(
        [sys.executable, '-m', 'pytest', '-p', 'conftest', '-p', 'no:cacheprovider',
         '--rootdir', str(tmp_path), str(tmp_path / 'test_needy.py')],
        env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path,
        stdin=subprocess.DEVNULL)


def test_a_newcomer_gets_skips_and_the_list_of_what_was_not_checked(tmp_path):
    proc = run_suite(tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = proc.stdout.split('not checked here', 1)[1]
    assert '1 skipped: needs the ROS CLI and launch (ros2cli): run on a Jazzy lab PC' in summary
    assert '1 skipped: needs a headless browser (chromium): sudo apt-get install chromium ' \
        'chromium-driver' in summary
    assert '1 passed, 2 skipped' in proc.stdout


def test_ci_fails_what_it_requires_and_says_why(tmp_path):
    # the browser: TETRABOT_REQUIRE_ROS=1 also needs rclpy, which ./run compat has not
    proc = run_suite(tmp_path, BROWSER='1')
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert 'TETRABOT_REQUIRE_BROWSER=1 but this test needs a headless browser' in proc.stdout
    assert '1 failed, 1 passed, 1 skipped' in proc.stdout
