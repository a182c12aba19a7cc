"""
One parameter table per node: its page agrees with it, and the running nodes declare it.

Each node's page in docs/ (test/doctext.py: docs/nodes/NODE.md, the model's docs/model.md)
has the table under ``<!-- parameters: NODE ... -->``, and no other page or the README
has one. The docs half needs no rclpy (it also runs on the compat interpreter); the other half
starts every node executable with its real params files and reads its parameters back
over DDS (list_parameters, describe_parameters), as ``ros2 param describe`` does.
"""

import re
import subprocess
import sys
import time

from conftest import CONFIG
from doctext import docs_text, node_page, ROOT
import pytest
from tetrabot_ros.model.params import load_params, ModelParams
from tetrabot_ros.ros import parameters
from tetrabot_ros.ros.parameters import markdown, MODEL_NODES, NODES, Param, table
from tetrabot_ros.tools import graph
import yaml

MARKER = re.compile(r'<!-- parameters: (\w+) .*-->\n')


def readme_tables(text):
    """Return {node: [cells of each row]} of the tables under ``<!-- parameters: NODE -->``."""
    tables = {}
    for match in MARKER.finditer(text):
        lines = []
        for line in text[match.end():].splitlines():
            if not line.startswith('|'):
                break
            lines.append(line)
        tables.setdefault(match.group(1), []).append(
            [tuple(c.strip() for c in line.strip('|').split('|')) for line in lines[2:]])
    return tables


def spec_rows(node):
    """Return the cells of ``node``'s rows as its page must have them."""
    return [tuple(c.strip() for c in line.strip('|').split('|'))
            for line in markdown(node).splitlines()[2:]]


@pytest.mark.parametrize('node', NODES)
def test_the_page_table_of_each_node_is_its_parameter_table(node):
    page = node_page(node)
    where = page.relative_to(ROOT)
    tables = readme_tables(page.read_text())
    assert len(tables.get(node, ())) == 1, (
        f'{where} needs exactly one table under "<!-- parameters: {node} ... -->"; print it '
        f'with: python -m tetrabot_ros.ros.parameters --markdown {node}')
    assert len(readme_tables(docs_text())[node]) == 1, (
        f'the {node} table belongs on {where} alone (README and docs/ have another)')
    documented = {r[0]: r for r in tables[node][0]}
    spec = {r[0]: r for r in spec_rows(node)}
    problems = [f'{name}: in {where}, not declared' for name in documented
                if name not in spec]
    problems += [f'{name}: declared, missing from {where}' for name in spec
                 if name not in documented]
    problems += [f'{name}: page {documented[name]} != table {spec[name]}'
                 for name in spec if name in documented and documented[name] != spec[name]]
    assert not problems, (f'{where} and the {node} table disagree (regenerate with python -m '
                          f'tetrabot_ros.ros.parameters --markdown {node}):\n  '
                          + '\n  '.join(problems))


def test_the_page_check_sees_a_changed_default():
    text = node_page('pressure_driver').read_text()
    rows = readme_tables(text)['pressure_driver'][0]
    assert ('`max_pressure_bar`', 'float', '3.0', '0.0 .. 9.0', 'bar', 'yes') == rows[6][:6]
    changed = text.replace('| `max_pressure_bar` | float | 3.0 |',
                           '| `max_pressure_bar` | float | 4.0 |')
    assert readme_tables(changed)['pressure_driver'][0] != spec_rows('pressure_driver')


def test_model_parameter_meanings_live_in_modelparams():
    import dataclasses

    fields = dataclasses.fields(ModelParams)
    assert all(f.metadata['description'] and 'unit' in f.metadata for f in fields)
    rows = table('model')
    assert [r.name for r in rows] == [f.name for f in fields]
    assert rows[0].unit == 'm' and rows[0].default == load_params().limb_length
    # config/tetrabot.yaml holds values; the meanings are not repeated there
    assert '#' not in (CONFIG / 'tetrabot.yaml').read_text().split('ros__parameters:')[1]


@pytest.mark.parametrize('row, message', [
    ({'kind': 'double', 'default': 1}, 'is not a double'),
    ({'kind': 'integer', 'default': 1.0}, 'is not a integer'),
    ({'kind': 'float', 'default': 1.0}, 'type must be one of'),
    ({'kind': 'string', 'default': 'a', 'limits': (0, 1)}, 'only integer and double'),
    ({'kind': 'string', 'default': 'a', 'description': 'a | b'}, 'must not contain |'),
])
def test_a_row_whose_type_default_or_range_disagree_is_refused(row, message):
    with pytest.raises(ValueError, match=message):
        Param('p', **row)


def test_range_ends_may_name_a_model_parameter():
    row = Param('r', 'double', 0.08, (0.0, 'rho_max'), 'm', 'radius')
    assert row.bounds(load_params(rho_max=0.1)) == (0.0, 0.1, 0.0)
    assert row.text() == 'radius [m]'
    assert Param('n', 'integer', 3, (1, 9, 2)).bounds() == (1, 9, 2)


def test_the_markdown_command_prints_a_table():
    out = subprocess.run([sys.executable, '-m', 'tetrabot_ros.ros.parameters', '--markdown',
                          'robot_markers'], capture_output=True, text=True, check=True).stdout
    assert out.strip() == markdown('robot_markers')


# --- the running nodes declare their tables --------------------------------------------
#: Extra arguments a node needs to stay up without hardware or files.
#: Values each node needs here, as a params file loaded last (a -p would lose to a
#: node section of the config and stop the node).
EXTRA = {'stereo_camera': {'device': '/nonexistent/video99'},
         'operator_console': {'port': 0}}
#: Parameters every rclpy node has.
ROS_OWN = {'use_sim_time', 'start_type_description_service'}


def declared(node):
    """Return the rows ``node`` declares when run with its default backend or source."""
    rows = {'pressure_driver': parameters.PRESSURE_DRIVER + parameters.backend_parameters('mock'),
            'daq_joystick': parameters.DAQ_JOYSTICK + parameters.source_parameters('mock')
            }.get(node) or table(node)
    if node in MODEL_NODES:
        rows += table('model')
    return rows


def describe(ros_node, node, timeout=40.0, resend_s=5.0):
    """
    Return {name: ParameterDescriptor} of the running node ``node``, over DDS.

    A request sent as soon as the service is seen can lose its response (the server's
    response writer not yet matched with this client's reader: rmw_cyclonedds#187 and
    its kin), so an unanswered request is sent again every ``resend_s``.
    """
    from rcl_interfaces.srv import DescribeParameters, ListParameters

    names = None
    for srv, kind in (('list_parameters', ListParameters),
                      ('describe_parameters', DescribeParameters)):
        client = ros_node.create_client(kind, f'/{node}/{srv}')
        assert ros_node.spin_until(client.service_is_ready, timeout), f'{node}: no {srv}'
        request = kind.Request()
        if names is not None:
            request.names = names
        deadline = time.monotonic() + timeout
        future = client.call_async(request)
        while not ros_node.spin_until(future.done, resend_s):
            assert time.monotonic() < deadline, f'{node}: {srv} did not answer'
            future = client.call_async(request)
        if names is None:
            names = list(future.result().result.names)
    return dict(zip(names, future.result().descriptors))


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('node', [exe for exe, _, _ in graph.NODES if exe in NODES])
def test_each_node_declares_its_table_with_ranges_units_and_read_only(
        node, start_node, ros_node, tmp_path):
    from rcl_interfaces.msg import ParameterType

    files = [a for path in graph.params_files(node, CONFIG) for a in ('--params-file', path)]
    if node in EXTRA:
        extra = tmp_path / 'extra.yaml'
        extra.write_text(yaml.safe_dump({f'/**/{node}': {'ros__parameters': EXTRA[node]}}))
        files += ['--params-file', str(extra)]
    proc = start_node(node, *files)
    try:
        found = describe(ros_node, node)
    finally:
        proc.stop()
    rows = {r.name: r for r in declared(node)}
    assert set(found) - ROS_OWN == set(rows), proc.output()
    model = load_params()
    for name, row in rows.items():
        d = found[name]
        assert (d.read_only, d.description) == (row.read_only, row.text()), name
        assert d.type == getattr(ParameterType, f'PARAMETER_{row.kind.upper()}'), name
        ranges = [(r.from_value, r.to_value, r.step)
                  for r in (*d.floating_point_range, *d.integer_range)]
        assert ranges == ([row.bounds(model)] if row.limits else []), name
