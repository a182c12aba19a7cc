"""
Message definition text as rosbag2's MCAP plugin stores it in a schema record.

Format (schema encoding ``ros2msg``, MCAP spec, ``ros2`` profile; rosbag2_storage_mcap
``message_definition_cache``): the type's own ``.msg`` file, then for each type it
uses, depth first and each only once, a newline, a line of 80 ``=``, a line
``MSG: pkg/Type`` and that type's ``.msg`` file. Dependencies of one file are
taken in sorted order, as rosbag2 does. A type with no ``.msg`` but an ``.idl``
file is stored as ``ros2idl``: every section, the first included, starts with
the separator and ``IDL: pkg/msg/Type``.

Interface files are looked up under ``<prefix>/share/<pkg>/msg/`` for each prefix
of ``AMENT_PREFIX_PATH`` and then ``sys.prefix`` (where the ROS 2 wheels put them).
"""

import functools
import json
import os
from pathlib import Path
import re
import sys

SEPARATOR = '=' * 80
PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'))
_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg|srv|action)/)?([A-Za-z][A-Za-z0-9_]*)$')
_IDL_INCLUDE = re.compile(r'^#include\s+["<]([A-Za-z0-9_/]+)\.idl[">]', re.MULTILINE)


class DefinitionNotFound(LookupError):
    """No interface file for a type under any searched prefix."""


def split_type(type_name):
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, 'msg', 'Type')``."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f'not a ROS interface type name: {type_name!r}')
    package, kind, name = match.groups()
    return package, kind or 'msg', name


def normalize_type(type_name):
    """Return the ROS 2 form ``pkg/msg/Type`` of ``pkg/Type`` or ``pkg/msg/Type``."""
    return '/'.join(split_type(type_name))


def share_prefixes(search_paths=None):
    """Install prefixes searched for ``share/<pkg>``, in order, without duplicates."""
    if search_paths is None:
        search_paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                        if p] + [sys.prefix]
    seen, result = set(), []
    for path in search_paths:
        path = Path(path)
        if path not in seen:
            seen.add(path)
            result.append(path)
    return tuple(result)


def interface_file(type_name, extension='.msg', search_paths=None):
    """Path of ``share/<pkg>/<kind>/<Type><extension>`` under the first prefix that has it."""
    package, kind, name = split_type(type_name)
    for prefix in share_prefixes(search_paths):
        candidate = prefix / 'share' / package / kind / f'{name}{extension}'
        if candidate.is_file():
            return candidate
    return None


def msg_dependencies(text, package):
    """
    Non-primitive field types of a ``.msg`` text as ``pkg/Type``, sorted.

    A type without a package is in ``package``. Constants, comments, array
    bounds and string bounds are handled as in the ROS 2 ``.msg`` grammar.
    """
    deps = set()
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        field_type = re.split(r'[\[<]', field_type, maxsplit=1)[0]
        if field_type in PRIMITIVE_TYPES or not field_type:
            continue
        if '/' not in field_type:
            field_type = f'{package}/{field_type}'
        deps.add(field_type)
    return sorted(deps)


def _read(path):
    return path.read_text(encoding='utf-8')


@functools.lru_cache(maxsize=256)
def _definition(type_name, search_paths):
    package, kind, name = split_type(type_name)
    root = f'{package}/{kind}/{name}'
    if interface_file(root, '.msg', search_paths) is not None:
        return 'ros2msg', _assemble(root, '.msg', search_paths)
    if interface_file(root, '.idl', search_paths) is not None:
        return 'ros2idl', f'{SEPARATOR}\nIDL: {root}\n' + _assemble(root, '.idl', search_paths)
    raise DefinitionNotFound(
        f'no .msg or .idl file for {type_name} under '
        + ', '.join(str(p / 'share' / package) for p in share_prefixes(search_paths)))


def _assemble(root, extension, search_paths):
    seen = set()
    tag = 'MSG' if extension == '.msg' else 'IDL'

    def append(type_name, depth):
        if depth > 50:
            raise RecursionError(f'message definition of {root} nests deeper than 50 levels')
        path = interface_file(type_name, extension, search_paths)
        if path is None:
            raise DefinitionNotFound(f'no {extension} file for {type_name} (used by {root})')
        text = _read(path)
        if extension == '.msg':
            deps = msg_dependencies(text, split_type(type_name)[0])
        else:
            deps = sorted(set(_IDL_INCLUDE.findall(text)))
        for dep in deps:
            if dep not in seen:
                seen.add(dep)
                text += f'\n{SEPARATOR}\n{tag}: {dep}\n' + append(dep, depth + 1)
        return text

    return append(root, 0)


def message_definition(type_name, search_paths=None):
    """
    Return ``(schema_encoding, text)`` for a type, built from its installed interface files.

    Raises DefinitionNotFound if the type (or a type it uses) has no interface file.
    """
    paths = share_prefixes(search_paths)
    return _definition(type_name, paths)


def type_description_hash(type_name, search_paths=None):
    """
    Return the type's ``RIHS01_...`` hash from the ``.json`` rosidl installs by the ``.msg``.

    Returns '' when there is no such file (ROS distributions before Iron).
    """
    path = interface_file(type_name, '.json', search_paths)
    if path is None:
        return ''
    try:
        hashes = json.loads(_read(path)).get('type_hashes', [])
    except (OSError, ValueError):
        return ''
    wanted = normalize_type(type_name)
    for entry in hashes:
        if entry.get('type_name') == wanted:
            return entry.get('hash_string', '')
    return ''


def split_definition(text):
    """
    Split a ``ros2msg`` definition into ``[(type_name or '', section_text), ...]``.

    The first section (the root type) has the name ''. Inverse of the assembly above.
    """
    sections = [['', []]]
    lines = text.split('\n')
    i = 0
    while i < len(lines):
        if lines[i] == SEPARATOR and i + 1 < len(lines) and lines[i + 1].startswith('MSG: '):
            sections.append([lines[i + 1][5:].strip(), []])
            i += 2
            continue
        sections[-1][1].append(lines[i])
        i += 1
    return [(name, '\n'.join(body)) for name, body in sections]
