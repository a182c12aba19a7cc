"""
Sphinx configuration of the tetrabot_ros documentation.

``./run docs`` builds it (``sphinx-build -W --keep-going -b html docs docs/_build/html``);
rosdoc2 builds the same tree (rosdoc2.yaml points it here). Markdown pages go through
myst-parser, the API reference through autodoc and napoleon.
"""

from pathlib import Path
import sys

# The package from this checkout (rosdoc2 runs a copy of this file elsewhere: there the
# package comes from the workspace it builds in).
_checkout = Path(__file__).resolve().parents[1]
if (_checkout / 'tetrabot_ros' / '__init__.py').is_file():
    sys.path.insert(0, str(_checkout))

project = 'tetrabot_ros'
author = 'tetrabot_ros maintainers'
copyright = 'tetrabot_ros maintainers, Apache-2.0'   # noqa: A001 (Sphinx's name)
release = '0.1.0'
version = '0.1'

extensions = [
    'myst_parser',
    'sphinx.ext.autodoc',
    'sphinx.ext.napoleon',
]
source_suffix = {'.rst': 'restructuredtext', '.md': 'markdown'}
root_doc = 'index'
exclude_patterns = ['_build', 'gaits']
# Code blocks without a language are text (folder trees, diagrams, logs).
highlight_language = 'none'

# Markdown: GitHub-style anchors for links like model.md#parameters.
myst_heading_anchors = 3

# autodoc imports each module; the layers documented need no rclpy, but ROS message
# packages and the optional hardware and physics libraries need not be installed.
autodoc_mock_imports = [
    'rclpy', 'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs', 'nav_msgs',
    'rcl_interfaces', 'rosgraph_msgs', 'sensor_msgs', 'std_msgs', 'std_srvs',
    'stereo_msgs', 'tf2_msgs', 'visualization_msgs', 'nidaqmx', 'can', 'mujoco',
]
autodoc_member_order = 'bysource'
autodoc_typehints = 'description'
napoleon_google_docstring = True
napoleon_numpy_docstring = True

html_theme = 'alabaster'
