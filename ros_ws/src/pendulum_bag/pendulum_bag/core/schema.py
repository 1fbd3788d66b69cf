"""Schema text (``ros2msg``) and type hashes of ROS 2 message types, the way rosbag2 writes them.

The schema of a type is its ``.msg`` file verbatim, followed by every dependency once, visited
depth-first with the dependencies of each type in sorted order, each preceded by
``"\\n" + "=" * 80 + "\\nMSG: pkg/Type\\n"``. Dependencies are named without ``/msg/``.

The ``.msg`` files are looked up under ``<prefix>/share/<pkg>/msg/`` for every prefix of
``AMENT_PREFIX_PATH``, then ``sys.prefix`` (the PyPI wheels install there), then the prefix the
package's Python module was installed under (a colcon workspace that was sourced only through
``PYTHONPATH``). This module never imports the message packages, so it works for the stack's own
``pendulum_msgs`` as for ``std_msgs``.
"""

from collections.abc import Iterable
import importlib.util
import json
import os
from pathlib import Path
import re
import sys

from .errors import SchemaNotFoundError

SEPARATOR = '=' * 80
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})
# First word of a line, an optional array suffix, then whitespace: the field (or constant) type.
_FIELD_TYPE = re.compile(r'^\s*([A-Za-z0-9_/]+)(?:\[[^\]]*\])?\s+')
_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$')


def split_type_name(type_name: str) -> tuple[str, str]:
    """Split ``pkg/msg/Type`` (or ``pkg/Type``) into package and type.

    Parameters
    ----------
    type_name : str
        The ROS 2 type name.

    Returns
    -------
    tuple of str
        ``(package, type)``.

    Raises
    ------
    ValueError
        If the name does not have that form (only messages, not services or actions).
    """
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f'not a message type name: {type_name!r} (expected pkg/msg/Type)')
    return match.group(1), match.group(2)


def search_prefixes() -> list[Path]:
    """The install prefixes searched for interface definitions, in order, without duplicates.

    Returns
    -------
    list of pathlib.Path
    """
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    seen, result = set(), []
    for prefix in prefixes:
        path = Path(prefix)
        if path not in seen:
            seen.add(path)
            result.append(path)
    return result


def _module_prefix(package):
    # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py -> <prefix>; find_spec on a
    # top-level name locates the package without importing (executing) it.
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    location = Path(next(iter(spec.submodule_search_locations)))
    return location.parents[3] if len(location.parents) > 3 else None


def find_interface_file(type_name: str, suffix: str = '.msg',
                        prefixes: Iterable[str | os.PathLike] | None = None) -> Path | None:
    """Locate ``<prefix>/share/<pkg>/msg/<Type><suffix>``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.
    suffix : str
        ``.msg`` for the definition, ``.json`` for the type description with hashes.
    prefixes : list of path-like, optional
        Prefixes to search; default :func:`search_prefixes` plus the module's own prefix.

    Returns
    -------
    pathlib.Path or None
    """
    package, name = split_type_name(type_name)
    if prefixes is None:
        candidates = search_prefixes()
        module_prefix = _module_prefix(package)
        if module_prefix is not None:
            candidates.append(module_prefix)
    else:
        candidates = [Path(p) for p in prefixes]
    for prefix in candidates:
        path = prefix / 'share' / package / 'msg' / (name + suffix)
        if path.is_file():
            return path
    return None


def message_dependencies(package: str, text: str) -> list[str]:
    """The message types a ``.msg`` text depends on, as sorted ``pkg/Type`` names.

    Parameters
    ----------
    package : str
        The package of the message itself (a bare ``Foo`` means ``<package>/Foo``).
    text : str
        The ``.msg`` text.

    Returns
    -------
    list of str
    """
    deps = set()
    for line in text.splitlines():
        match = _FIELD_TYPE.match(line)
        if not match:
            continue
        field_type = match.group(1)
        # Bounded strings (string<=N) never match the pattern; the rest of the primitives here.
        if field_type in PRIMITIVE_TYPES:
            continue
        parts = field_type.split('/')
        if len(parts) == 1:
            deps.add(f'{package}/{parts[0]}')
        elif len(parts) == 2:
            deps.add(field_type)
        elif len(parts) == 3 and parts[1] == 'msg':
            deps.add(f'{parts[0]}/{parts[2]}')
        else:
            raise ValueError(f'cannot parse field type {field_type!r} in {package}')
    return sorted(deps)


def _read_msg(type_name, prefixes):
    path = find_interface_file(type_name, '.msg', prefixes)
    if path is None:
        searched = ', '.join(str(p) for p in (prefixes or search_prefixes()))
        raise SchemaNotFoundError(
            None, f'no .msg definition of {type_name} under share/ of {searched} '
            '(is its package built and the workspace sourced?)')
    # Verbatim: bytes decoded as UTF-8, newlines untouched (no universal-newline translation).
    return path.read_bytes().decode('utf-8')


def schema_text(type_name: str, prefixes: Iterable[str | os.PathLike] | None = None) -> str:
    """The ``ros2msg`` schema text of a message type, as rosbag2 (Jazzy) writes it.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.
    prefixes : list of path-like, optional
        Prefixes to search instead of the defaults.

    Returns
    -------
    str

    Raises
    ------
    SchemaNotFoundError
        If the type or one of its dependencies has no ``.msg`` file.
    """
    package, name = split_type_name(type_name)
    root_text = _read_msg(type_name, prefixes)
    parts = [root_text]
    seen = set()

    def append_dependencies(dep_package, text):
        for dep in message_dependencies(dep_package, text):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = _read_msg(dep, prefixes)
            parts.append(f'\n{SEPARATOR}\nMSG: {dep}\n{dep_text}')
            append_dependencies(dep.split('/')[0], dep_text)

    append_dependencies(package, root_text)
    return ''.join(parts)


def type_hash(type_name: str, prefixes: Iterable[str | os.PathLike] | None = None) -> str:
    """The ``RIHS01_...`` type hash of a message type, from its installed type description.

    rosidl installs ``<Type>.json`` beside ``<Type>.msg`` with the hashes of the type and its
    dependencies; reading it avoids importing the message package.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.
    prefixes : list of path-like, optional

    Returns
    -------
    str
        The hash, or ``''`` when no description is installed (rosbag2 accepts an empty hash).
    """
    package, name = split_type_name(type_name)
    full_name = f'{package}/msg/{name}'
    path = find_interface_file(type_name, '.json', prefixes)
    if path is None:
        return ''
    try:
        description = json.loads(path.read_text(encoding='utf-8'))
        for entry in description.get('type_hashes', []):
            if entry.get('type_name') == full_name:
                value = entry.get('hash_string', '')
                return value if value.startswith('RIHS') else ''
    except (OSError, ValueError, AttributeError):
        pass
    return ''
