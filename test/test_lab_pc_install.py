"""
The lab-PC install (README, "On a ROS 2 Jazzy lab PC (apt)") as it runs on Ubuntu 24.04.

Keys: every rosdep key in package.xml must resolve for ubuntu:noble on Jazzy. The real
rosdep resolves them offline against the rosdistro snapshot in ``../shared/lab-pc``
(beside the repository; its SOURCES.md says where the snapshot is from), plus the
package's own source ``rosdep/tetrabot_ros.yaml`` as the README's sources.list.d line
adds it: ``../shared/lab-pc/rosdep-check``'s procedure with that one source more.

PEP 668: every pip the README's lab-PC block runs, its own lines and those rosdep runs
for the -pip keys, is tried as a dry run with no index (nothing is downloaded or
installed) on an externally managed interpreter, with the environment the block gives
it. A refusal (``externally-managed-environment``) fails the test; so does a pip of
the user's own that gets past PEP 668 by breaking the system packages. Only rosdep's
pip may, with PIP_BREAK_SYSTEM_PACKAGES, and only where the README says so.

Where ``../shared/lab-pc``, rosdep or an externally managed Python is missing these
tests skip; with TETRABOT_REQUIRE_ROS=1 (CI; test/needs.py) a missing snapshot or rosdep
fails them.
"""

import importlib.util
import os
from pathlib import Path
import re
import shlex
import subprocess
import sys

import needs
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
LAB_PC = ROOT.parent / 'shared' / 'lab-pc'
OWN_SOURCE = ROOT / 'rosdep' / 'tetrabot_ros.yaml'
README = ROOT / 'README.md'
SECTION = '### On a ROS 2 Jazzy lab PC (apt)'
TARGET = ('--rosdistro', 'jazzy', '--os=ubuntu:noble')
# The README block as it was when issue 15 was filed: the checker must refuse it.
OLD_BLOCK = """\
mkdir -p ~/ros2_ws/src && cd ~/ros2_ws/src && git clone <this repo> tetrabot_ros
cd ~/ros2_ws && rosdep install --from-paths src -y --ignore-src
pip install --user mcap mcap-ros2-support
"""
_REFUSED = 'externally-managed-environment'
_OPERATORS = {'&&', '||', ';', '|', '&'}


class Rosdep:
    """The real rosdep, offline, against the snapshot and the sources given (in order)."""

    def __init__(self, home, sources):
        self.home = home
        (home / 'sources').mkdir(parents=True)
        lines = ''.join(f'yaml file://{path}\n' for path in sources)
        (home / 'sources' / '20-default.list').write_text(lines)
        self.env = dict(os.environ, ROSDEP_SOURCE_PATH=str(home / 'sources'),
                        ROS_HOME=str(home / 'ros'), ROS_PYTHON_VERSION='3',
                        ROSDISTRO_INDEX_URL=f'file://{LAB_PC}/rosdistro/index-v4.yaml')
        update = self.run('update', '--rosdistro', 'jazzy')
        assert update.returncode == 0, update.stdout + update.stderr

    def run(self, *args):
        """Run ``rosdep ARGS``; return the completed process (text)."""
        script = 'import sys; from rosdep2.main import rosdep_main; rosdep_main(sys.argv[1:])'
        return subprocess.run([sys.executable, '-c', script, *args], env=self.env,
                              capture_output=True, text=True, timeout=300)

    def unresolved(self, keys):
        """Return the keys in ``keys`` that have no rule for ubuntu:noble on Jazzy."""
        proc = self.run('resolve', *keys, *TARGET)
        missing = re.findall(r"no rosdep rule for '([^']+)'", proc.stderr)
        assert missing or proc.returncode == 0, proc.stderr
        return sorted(missing)


def _snapshot_sources():
    base = LAB_PC / 'rosdistro' / 'rosdep'
    return [base / 'base.yaml', base / 'python.yaml']


@pytest.fixture(scope='module')
def rosdep_tool():
    """Check that the snapshot and rosdep are here (see the module docstring)."""
    if not (LAB_PC / 'rosdistro' / 'index-v4.yaml').is_file():
        needs.missing('ROS', 'the rosdistro snapshot offline',
                      'the lab-PC test harness beside the checkout, as CI has it')
    if importlib.util.find_spec('rosdep2') is None:
        needs.missing('ROS', 'rosdep', 'pip install -e ".[test]"')


@pytest.fixture(scope='module')
def lab_pc(rosdep_tool, tmp_path_factory):
    """Rosdep as the README sets it up: rosdistro's sources, then the package's own."""
    return Rosdep(tmp_path_factory.mktemp('rosdep'), _snapshot_sources() + [OWN_SOURCE])


@pytest.fixture(scope='module')
def rosdistro_only(rosdep_tool, tmp_path_factory):
    """Rosdep with rosdistro's sources alone (a lab PC without the package's source)."""
    return Rosdep(tmp_path_factory.mktemp('rosdep'), _snapshot_sources())


@pytest.fixture(scope='module')
def simulated_install(lab_pc):
    """Return the output of the README's rosdep install, simulated for Ubuntu 24.04."""
    proc = lab_pc.run('install', '--simulate', '--from-paths', str(ROOT), '--ignore-src',
                      '-y', *TARGET)
    assert proc.returncode == 0, f'rosdep install fails on a lab PC:\n{proc.stdout}{proc.stderr}'
    return proc.stdout


def _package_keys(rosdep):
    proc = rosdep.run('keys', '--from-paths', str(ROOT), '--ignore-src')
    assert proc.returncode == 0, proc.stderr
    keys = sorted(set(proc.stdout.split()))
    assert 'rclpy' in keys, f'rosdep found no package.xml under {ROOT}: {keys}'
    return keys


def _own_keys():
    return sorted(yaml.safe_load(OWN_SOURCE.read_text()))


@pytest.mark.slow
def test_every_key_in_package_xml_resolves_for_noble_jazzy(lab_pc):
    keys = _package_keys(lab_pc)
    assert lab_pc.unresolved(keys) == [], \
        'package.xml keys with no rosdep rule for ubuntu:noble (add them to ' \
        'rosdep/tetrabot_ros.yaml or use a key rosdistro has)'


@pytest.mark.slow
def test_rosdep_install_succeeds_and_takes_what_rosdistro_lacks_from_our_source(
        simulated_install):
    installs = simulated_install.split()
    for package in ('python3-lz4', 'python3-zstandard', 'ros-jazzy-domain-coordinator',
                    'mcap', 'mcap-ros2-support', 'nidaqmx', 'rosbags'):
        assert package in installs, simulated_install


@pytest.mark.slow
def test_own_source_only_adds_keys_rosdistro_lacks(rosdistro_only):
    """A key rosdistro has would be shadowed by it (its source comes first): dead weight."""
    own = _own_keys()
    assert own, f'{OWN_SOURCE} defines no key'
    assert rosdistro_only.unresolved(own) == own, \
        'rosdistro has these keys now: drop them from rosdep/tetrabot_ros.yaml'
    unused = set(own) - set(_package_keys(rosdistro_only))
    assert not unused, f'keys in rosdep/tetrabot_ros.yaml that package.xml does not use: {unused}'


@pytest.mark.slow
def test_rosdep_check_fails_without_our_source_on_one_of_our_keys(rosdep_tool):
    """``../shared/lab-pc/rosdep-check`` (rosdistro's sources only) stops on a key of ours."""
    proc = subprocess.run([str(LAB_PC / 'rosdep-check'), str(ROOT), sys.executable],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0, proc.stdout
    missing = re.findall(r'Cannot locate rosdep definition for \[([^\]]+)\]', proc.stderr)
    assert missing and set(missing) <= set(_own_keys()), proc.stderr


# --- PEP 668 -----------------------------------------------------------------------------

def _lab_pc_section():
    """Return the README's lab-PC subsection, up to the next heading outside a code block."""
    lines = README.read_text().split('\n')
    start = lines.index(SECTION) + 1
    fenced = False
    for end in range(start, len(lines)):
        fenced ^= lines[end].startswith('```')
        if not fenced and re.match(r'#{1,3} |<!-- section', lines[end]):
            break
    return '\n'.join(lines[start:end]) + '\n'


def _first_bash_block(section):
    match = re.search(r'^```bash\n(.*?)^```', section, flags=re.MULTILINE | re.DOTALL)
    assert match, f'no ```bash block in README section {SECTION!r}'
    return match.group(1)


def _commands(block):
    """Yield ``(env, argv)`` for each simple command of ``block``, ``export``s applied."""
    exported = {}
    for line in block.replace('\\\n', ' ').splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        lexer.commenters = '#'
        tokens, argv = list(lexer), []
        for token in tokens + [';']:
            if token not in _OPERATORS:
                argv.append(token)
                continue
            env = dict(exported)
            while argv and re.fullmatch(r'[A-Za-z_][A-Za-z0-9_]*=.*', argv[0]):
                name, value = argv.pop(0).split('=', 1)
                env[name] = value
            if argv[:1] == ['export']:
                exported.update(a.split('=', 1) for a in argv[1:] if '=' in a)
            elif argv:
                yield env, argv
            argv = []


def _strip_sudo(argv):
    if argv[:1] != ['sudo']:
        return argv
    rest = argv[1:]
    while rest and rest[0].startswith('-'):
        rest = rest[1:]
    return rest


def _pip_args(argv):
    """Return the arguments after ``pip`` if ``argv`` runs pip, else None; and the program."""
    argv = _strip_sudo(argv)
    name = os.path.basename(argv[0]) if argv else ''
    if re.fullmatch(r'pip(3(\.\d+)?)?', name):
        return argv[0], argv[1:]
    if re.fullmatch(r'python(3(\.\d+)?)?', name) and argv[1:3] == ['-m', 'pip']:
        return argv[0], argv[3:]
    return None, None


def _venvs(block):
    """Return the directories the block makes virtualenvs in (``python3 -m venv DIR``)."""
    found = []
    for _, argv in _commands(block):
        if len(argv) >= 4 and argv[1:3] == ['-m', 'venv']:
            found.append(os.path.normpath(argv[-1]))
    return found


def _externally_managed_python():
    """Return an interpreter pip refuses to install into (PEP 668), with pip; else skip."""
    for python in ('/usr/bin/python3', '/usr/bin/python3.12', '/usr/bin/python3.11'):
        if not os.access(python, os.X_OK):
            continue
        probe = subprocess.run(
            [python, '-c', 'import os, sys, sysconfig, pip; '
             'sys.exit(sys.prefix != sys.base_prefix or not os.path.isfile(os.path.join('
             'sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")))'],
            capture_output=True, timeout=60)
        if probe.returncode == 0:
            return python
    pytest.skip('no externally managed Python with pip here to show PEP 668 on')


def _dry_run(python, install_args, env):
    """Run ``pip install`` on ``python`` with nothing fetched or installed; return its output."""
    run_env = {k: v for k, v in os.environ.items() if not k.startswith('PIP_')}
    run_env.update({k: v for k, v in env.items() if k.startswith('PIP_')})
    run_env.update(PIP_CONFIG_FILE=os.devnull, PIP_NO_INDEX='1', PIP_DISABLE_PIP_VERSION_CHECK='1')
    proc = subprocess.run([python, '-m', 'pip', 'install', '--dry-run', '--no-index',
                           *install_args], env=run_env, capture_output=True, text=True,
                          timeout=120, stdin=subprocess.DEVNULL)
    return proc.stdout + proc.stderr


def _rosdep_pip_commands(simulated_install):
    """Return the ``pip install`` arguments ``rosdep install`` runs (its simulated commands)."""
    found = []
    for line in simulated_install.splitlines():
        _, args = _pip_args(shlex.split(line))
        if args and args[0] == 'install':
            found.append(args[1:])
    return found


def pep668_problems(block, section_text, rosdep_pips, python):
    """Return what in ``block`` relies on pip installing into an externally managed Python."""
    problems = []
    venvs = _venvs(block)
    for env, argv in _commands(block):
        program, args = _pip_args(argv)
        if program is not None and args[:1] == ['install']:
            if any(os.path.normpath(program).startswith(v + os.sep) for v in venvs):
                continue  # the block's own virtualenv: PEP 668 does not apply
            out = _dry_run(python, args[1:], env)
            if _REFUSED in out:
                problems.append(f'{shlex.join(argv)}: refused (PEP 668)')
            else:
                problems.append(f'{shlex.join(argv)}: pip into the system Python only by '
                                f'breaking its packages; install with rosdep or in a venv')
        elif _strip_sudo(argv)[:2] == ['rosdep', 'install']:
            for pip_args in rosdep_pips:
                if _REFUSED in _dry_run(python, pip_args, env):
                    problems.append(f'{shlex.join(argv)}: its pip install '
                                    f'{shlex.join(pip_args)} is refused (PEP 668): set '
                                    f'PIP_BREAK_SYSTEM_PACKAGES=1 for it')
                elif 'PIP_BREAK_SYSTEM_PACKAGES' not in section_text.replace(block, ''):
                    problems.append(f'{shlex.join(argv)}: the README does not say what '
                                    f"rosdep's pip installer needs (PIP_BREAK_SYSTEM_PACKAGES)")
    return problems


@pytest.fixture(scope='module')
def rosdep_pips(simulated_install):
    """Return the pip installs rosdep runs for the README's rosdep line."""
    return _rosdep_pip_commands(simulated_install)


def _inline_commands(section):
    """Return the commands the prose gives in backticks (``pip install ...`` and the like)."""
    spans = re.findall(r'(?<!`)`([^`\n]+)`(?!`)', re.sub(r'```.*?```', '', section,
                                                         flags=re.DOTALL))
    return ''.join(f'{span}\n' for span in spans
                   if re.match(r'(sudo |\S+=\S+ )*(\S*/)?(pip|python|rosdep)', span))


@pytest.mark.slow
def test_no_readme_lab_pc_install_step_needs_pip_into_the_system_python(rosdep_pips):
    assert rosdep_pips, 'rosdep installs nothing with pip? (the check below would be empty)'
    section = _lab_pc_section()
    block = _first_bash_block(section)
    python = _externally_managed_python()
    assert pep668_problems(block, section, rosdep_pips, python) == []
    assert pep668_problems(_inline_commands(section), section.replace(block, ''),
                           rosdep_pips, python) == []


@pytest.mark.slow   # runs pip in a fresh externally managed Python
def test_the_pip_install_user_the_issue_reported_is_refused():
    """The check above fails on the README as issue 15 found it, and on the usual escapes."""
    python = _externally_managed_python()
    assert any('refused (PEP 668)' in p
               for p in pep668_problems(OLD_BLOCK, '', [], python)), OLD_BLOCK
    escapes = ('sudo pip3 install -U mcap\n'
               'python3 -m pip install --break-system-packages mcap\n'
               'PIP_BREAK_SYSTEM_PACKAGES=1 pip install mcap\n')
    assert len(pep668_problems(escapes, '', [], python)) == 3
    fine = 'python3 -m venv ~/tb-venv\n~/tb-venv/bin/pip install mcap\n'
    assert pep668_problems(fine, '', [], python) == []
    # rosdep's own pip: refused without the setting, allowed with it once the README says so.
    rosdep_line = 'rosdep install --from-paths src -y --ignore-src\n'
    said = 'rosdep runs pip: set PIP_BREAK_SYSTEM_PACKAGES=1'
    assert pep668_problems(rosdep_line, said, [['-U', 'mcap']], python) != []
    assert pep668_problems('PIP_BREAK_SYSTEM_PACKAGES=1 ' + rosdep_line, '',
                           [['-U', 'mcap']], python) != []
    assert pep668_problems('PIP_BREAK_SYSTEM_PACKAGES=1 ' + rosdep_line, said,
                           [['-U', 'mcap']], python) == []


@pytest.mark.slow
def test_node_executables_are_found_in_a_colcon_install(tmp_path):
    """On a lab PC the console scripts are in install/<pkg>/lib/tetrabot_ros, not on PATH."""
    prefix = tmp_path / 'install' / 'tetrabot_ros'
    script = prefix / 'lib' / 'tetrabot_ros' / 'pressure_driver'
    script.parent.mkdir(parents=True)
    script.write_text('#!/bin/sh\n')
    # Another interpreter than the one the package is installed next to, as /usr/bin/python3.
    python = Path(sys.base_prefix) / 'bin' / Path(sys.executable).name
    if not python.is_file() or python.parent == Path(sys.executable).parent:
        pytest.skip('no interpreter here without our console scripts beside it')
    code = ('import sys; sys.path.insert(0, sys.argv[1]); '
            'from tetrabot_ros.tools.graph.processes import executable; '
            'print(executable("pressure_driver"))')
    env = dict(os.environ, AMENT_PREFIX_PATH=f'{tmp_path}/other{os.pathsep}{prefix}',
               PATH='/usr/bin:/bin')
    proc = subprocess.run([str(python), '-c', code, str(ROOT)], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(script)
