"""
The folder tree is the architecture: each layer imports only the layers below it.

Every import of every module counts, lazy (function-level) ones included:

- ``model/`` imports nothing of ours outside ``model/``;
- ``core/`` imports only ``model/`` and ``interfaces``;
- ``interfaces``, ``hardware/``, ``vision/`` and ``bag/`` import nothing of ``core/``,
  ``ros/`` or ``tools/``;
- only ``ros/`` imports rclpy, launch or ROS message packages; ``tools/`` is the top;
- no module imports itself back through others (no cycles).
"""

import ast
from pathlib import Path
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'tetrabot_ros'

#: What each layer may import of ours (by top-level part under tetrabot_ros).
ALLOWED = {
    'model': {'model'},
    'core': {'model', 'core', 'interfaces'},
    'interfaces': {'model', 'interfaces'},
    'hardware': {'model', 'interfaces', 'hardware', 'install_hint'},
    'vision': {'model', 'interfaces', 'vision'},
    'bag': {'bag', 'install_hint'},
    'install_hint': set(),
    'signals': set(),
    'sim': {'model', 'interfaces', 'hardware', 'vision', 'sim', 'install_hint', 'signals'},
    'ros': {'model', 'core', 'interfaces', 'hardware', 'vision', 'bag', 'sim', 'ros',
            'install_hint', 'signals'},
    'tools': None,   # the top: anything
    '__init__': set(),
}

#: Imports that mean ROS: only ros/ may have them.
ROS_ROOTS = ('rclpy', 'launch', 'launch_ros', 'rcl_interfaces', 'builtin_interfaces',
             'rosidl_runtime_py', 'rosgraph_msgs')


def is_ros(module):
    """Return whether ``module`` is rclpy, launch or a ROS interface package."""
    top = module.split('.')[0]
    return top in ROS_ROOTS or top.endswith(('_msgs', '_srvs'))


def modules():
    """Yield (dotted name, path, is_package) of every module of the package."""
    for path in sorted((ROOT / PACKAGE).rglob('*.py')):
        parts = list(path.relative_to(ROOT).with_suffix('').parts)
        is_pkg = parts[-1] == '__init__'
        if is_pkg:
            parts = parts[:-1]
        yield '.'.join(parts), path, is_pkg


MODULES = {name: (path, is_pkg) for name, path, is_pkg in modules()}


def imports_of(name):
    """Return the absolute module names ``name`` imports (every import statement)."""
    path, is_pkg = MODULES[name]
    return imports_in(path.read_text(), name, is_pkg)


def imports_in(source, name, is_pkg=False):
    """Return the absolute module names the source of module ``name`` imports."""
    tree = ast.parse(source)
    package = name.split('.') if is_pkg else name.split('.')[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            subs = [f'{target}.{a.name}' for a in node.names if f'{target}.{a.name}' in MODULES]
            found.update(subs or [target])
    return found


def layer(name):
    """Return the layer of one of our modules: model, core, ros, tools, interfaces, ..."""
    parts = name.split('.')
    return parts[1] if len(parts) > 1 else '__init__'


GRAPH = {name: imports_of(name) for name in MODULES}


def ours(target):
    """Return the module of ours ``target`` names (a module or a package), or None."""
    while target and target not in MODULES:
        target = target.rpartition('.')[0]
    return target if target and target.startswith(PACKAGE) else None


@pytest.mark.parametrize('name', sorted(MODULES))
def test_the_module_imports_only_layers_below_it(name):
    allowed = ALLOWED.get(layer(name), set())
    wrong = []
    for target in GRAPH[name]:
        if is_ros(target) and layer(name) not in ('ros', 'tools'):
            wrong.append(f'{target} (only ros/ imports ROS)')
        elif is_ros(target) and layer(name) == 'tools':
            wrong.append(f'{target} (tools/ reaches ROS through ros/)')
        mod = ours(target)
        if mod and allowed is not None and layer(mod) not in allowed and mod != PACKAGE:
            wrong.append(f'{mod} ({layer(name)}/ may import {sorted(allowed) or "nothing"})')
    assert not wrong, f'{name} imports ' + ', '.join(sorted(wrong))


def test_every_module_is_in_a_layer():
    assert {layer(n) for n in MODULES} <= set(ALLOWED), sorted(
        {layer(n) for n in MODULES} - set(ALLOWED))


def test_no_import_cycles():
    """Tarjan's strongly connected components over our modules; any of size > 1 is a cycle."""
    edges = {n: {m for t in GRAPH[n] if (m := ours(t)) and m != n} for n in MODULES}
    index, low, stack, on, cycles = {}, {}, [], set(), []
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(edges)))

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    assert not cycles, f'import cycles: {cycles}'


def test_the_checks_see_lazy_and_relative_imports():
    source = ('from .kinematics import G_MAX\n'
              'def f():\n'
              '    from ..ros import lifecycle\n'
              '    import rclpy\n')
    found = imports_in(source, f'{PACKAGE}.model.gait')
    assert {f'{PACKAGE}.model.kinematics', f'{PACKAGE}.ros.lifecycle', 'rclpy'} <= found
