"""
Docstrings as ament_pep257 checks them in ROS 2 packages (its "ament" convention).

The same check as the ``test_pep257.py`` that ``ros2 pkg create --build-type
ament_python`` writes. Note the ament convention differs from pydocstyle's default:
a multi-line docstring starts its summary on the second line (D213, not D212).
"""

import logging
from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]
LINTED = ('tetrabot_ros', 'test', 'benchmarks', 'launch', 'setup.py')


@pytest.mark.linter
@pytest.mark.pep257
@pytest.mark.slow   # the whole tree
def test_pep257(monkeypatch, capsys, caplog):
    caplog.set_level(logging.WARNING, logger='pydocstyle.utils')  # no line per file
    monkeypatch.chdir(ROOT)
    rc = main(argv=[p for p in LINTED if (ROOT / p).exists()])
    captured = capsys.readouterr()
    checked = {(ROOT / line.split(' ', 1)[1]).resolve()
               for line in captured.out.splitlines() if line.startswith('checking ')}
    cli = ROOT / 'tetrabot_ros' / 'tools' / 'cli.py'
    for expected in (ROOT / 'setup.py', cli, Path(__file__)):
        assert expected in checked, f'pep257 did not check {expected}'
    problems = [line for line in captured.err.splitlines() if ': D' in line]
    if rc != 0:
        pytest.fail(f'Found {len(problems)} docstring problems:\n' + '\n'.join(problems),
                    pytrace=False)
