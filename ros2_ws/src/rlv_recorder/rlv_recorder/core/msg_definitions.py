"""Full ``ros2msg`` message definitions and type hashes from the installed interface files.

Executive summary
-----------------
A rosbag2 MCAP file stores, per schema, the complete text of the message definition: the
``.msg`` file of the type itself followed by every type it depends on (transitively), each
introduced by a line of 80 ``=`` and ``MSG: pkg/Type`` (MCAP ``ros2`` profile, rosbag2's
``LocalMessageDefinitionSource``). The dependency is named as the fields name it,
``pkg/Type`` without ``/msg/``: Foxglove's parser (``@foxglove/rosmsg``, ``{ros2: true}``)
resolves a field ``std_msgs/Header header`` only against ``MSG: std_msgs/Header`` and fails
on ``MSG: std_msgs/msg/Header``; ``mcap_ros2`` and ``rosbags`` accept both. Readers decode the
messages from this text alone, without the ROS packages installed. `dependency_header`
writes the line; `normalise_definition` rewrites the long form of older bags.

Inputs are the ``share/<pkg>/msg/<Type>.msg`` files of the ament prefixes
(``AMENT_PREFIX_PATH``, else ``sys.prefix``). The RIHS01 type-description hash that rosbag2
writes as ``type_description_hash`` is read from the ``<Type>.json`` file that
``rosidl_generator_type_description`` installs beside the ``.msg`` file.

Limitations: ``.msg`` only (no ``.idl``-only types); unknown types raise
`MessageDefinitionError` naming the type and the directories searched.
"""
import json
import os
import re
import sys

SEPARATOR = '=' * 80

PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
))

_ARRAY_SUFFIX = re.compile(r'\[[^\]]*\]$')
_BOUND = re.compile(r'<=\d+$')


class MessageDefinitionError(LookupError):
    """A message type whose interface files cannot be found or parsed."""


def ament_prefixes():
    """Install prefixes to search, in ``AMENT_PREFIX_PATH`` order (``sys.prefix`` last)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    return prefixes


def split_type_name(type_name):
    """Split ``pkg/msg/Type`` (or ``pkg/Type``) into ``(pkg, Type)``; ValueError otherwise."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg' and all(parts):
        return parts[0], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    raise ValueError(f'message type {type_name!r} is not of the form pkg/msg/Type')


def _find_file(package, name, extension):
    searched = []
    for prefix in ament_prefixes():
        path = os.path.join(prefix, 'share', package, 'msg', name + extension)
        searched.append(os.path.dirname(path))
        if os.path.isfile(path):
            return path
    raise MessageDefinitionError(
        f'no {name}{extension} for {package}/msg/{name} in {", ".join(searched)}')


def msg_text(type_name):
    """Text of the ``.msg`` file of ``pkg/msg/Type``."""
    package, name = split_type_name(type_name)
    with open(_find_file(package, name, '.msg'), encoding='utf-8') as handle:
        return handle.read()


def field_types(text, package):
    """Fully qualified non-primitive field types of a ``.msg`` text, in field order.

    Constants (``TYPE NAME=VALUE``) are primitive by rule and skipped. A bare ``Type`` refers
    to the package of the message itself; ``pkg/Type`` to ``pkg/msg/Type``.
    """
    found = []
    for raw_line in text.splitlines():
        line = raw_line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        base = _BOUND.sub('', _ARRAY_SUFFIX.sub('', field_type))
        if base in PRIMITIVES:
            continue
        if '/' in base:
            dep_package, dep_name = split_type_name(base)
        else:
            dep_package, dep_name = package, base
        found.append(f'{dep_package}/msg/{dep_name}')
    return found


def dependencies(type_name):
    """Every type ``type_name`` depends on, depth-first in field order, each once."""
    root = '{}/msg/{}'.format(*split_type_name(type_name))
    ordered, seen = [], {root}

    def visit(name):
        package, _ = split_type_name(name)
        for dep in field_types(msg_text(name), package):
            if dep not in seen:
                seen.add(dep)
                ordered.append(dep)
                visit(dep)

    visit(root)
    return ordered


def dependency_header(type_name):
    """``MSG: pkg/Type`` for ``pkg/msg/Type`` (the form the fields and rosbag2 use)."""
    return 'MSG: {}/{}'.format(*split_type_name(type_name))


_LONG_HEADER = re.compile(r'^MSG: ([^/\s]+)/msg/([^/\s]+)[ \t]*$', re.MULTILINE)


def normalise_definition(text):
    """A ``ros2msg`` schema text with every ``MSG: pkg/msg/Type`` line as ``MSG: pkg/Type``."""
    return _LONG_HEADER.sub(r'MSG: \1/\2', text)


def full_definition(type_name):
    """The ``ros2msg`` schema text: the type's ``.msg`` then each dependency after a separator.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    str
        ``<Type.msg>\\n====...====\\nMSG: dep/Dep\\n<Dep.msg>...``
    """
    parts = [msg_text(type_name).rstrip('\n')]
    for dep in dependencies(type_name):
        parts.append(f'{SEPARATOR}\n{dependency_header(dep)}\n{msg_text(dep).rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'


def type_description_hash(type_name):
    """RIHS01 hash of the type from its installed ``.json``, or '' when none is installed."""
    package, name = split_type_name(type_name)
    try:
        path = _find_file(package, name, '.json')
    except MessageDefinitionError:
        return ''
    with open(path, encoding='utf-8') as handle:
        hashes = json.load(handle).get('type_hashes', [])
    wanted = f'{package}/msg/{name}'
    for entry in hashes:
        if entry.get('type_name') == wanted:
            return entry.get('hash_string', '')
    return ''


def first_field_is_time(type_name):
    """True when the message starts with a ``std_msgs/Header`` or a ``builtin_interfaces/Time``.

    Then the CDR payload starts with ``int32 sec, uint32 nanosec`` (the header's stamp or the
    time itself), which `rlv_recorder.core.stamps.leading_stamp_ns` reads without decoding.
    """
    package, _ = split_type_name(type_name)
    if '{}/msg/{}'.format(*split_type_name(type_name)) == 'builtin_interfaces/msg/Time':
        return True
    for raw_line in msg_text(type_name).splitlines():
        line = raw_line.split('#', 1)[0].strip()
        if not line or '=' in line or len(line.split()) < 2:
            continue  # blank, comment or constant
        field_type = line.split()[0]
        if _ARRAY_SUFFIX.search(field_type) or field_type in PRIMITIVES:
            return False
        qualified = ('{}/msg/{}'.format(*split_type_name(field_type)) if '/' in field_type
                     else f'{package}/msg/{field_type}')
        return qualified in ('std_msgs/msg/Header', 'builtin_interfaces/msg/Time')
    return False
