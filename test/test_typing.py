"""
The pure layers' public API is typed: ``mypy --strict`` on model/ and core/ finds nothing.

As rosbags checks itself: the check runs as a test, so an untyped or mistyped function
in model/ or core/ fails the suite. Skipped only where mypy is not installed (it is in
the ``test`` extra of setup.py).
"""

import importlib.util
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize('layer', ['model', 'core'])
def test_mypy_strict_finds_no_error(layer, request, tmp_path_factory):
    if importlib.util.find_spec('mypy') is None:
        pytest.skip('mypy is not installed (pip install -e ".[test]")')
    # pytest's cache keeps mypy's warm between runs; without it (-p no:cacheprovider) a temp
    cache = (request.config.cache.mkdir('mypy') if hasattr(request.config, 'cache')
             else tmp_path_factory.mktemp('mypy'))
    result = subprocess.run(
        [sys.executable, '-m', 'mypy', '--strict', '--no-color-output', '--cache-dir',
         str(cache), f'tetrabot_ros/{layer}'],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f'mypy --strict tetrabot_ros/{layer}:\n{result.stdout}' \
                                   f'{result.stderr}'
