"""ROS 2 parameter files (``--ros-args --params-file`` format) read without ROS.

The same YAML configures the nodes and the in-process reference loop::

    /**:
      ros__parameters:
        dt: 0.01          # s
    outer_controller:
      ros__parameters:
        law: proposed

``load_param_file`` returns ``{node_name: {param: value}}`` where every node's block has the
``/**`` keys merged underneath its own. Nested dicts are flattened with dots
(``seso: {beta_1: 4}`` -> ``seso.beta_1``) exactly as rclpy does.

Every consumer declares the keys it reads, with their defaults, once (its core's
parameter declarations); `check_known_keys` refuses any other key, naming the closest
declared one, so that a typo (``kl`` for ``k1``) is an error instead of a silently
ignored line.
"""
import difflib
import os

import yaml

WILDCARD = '/**'
_FAST_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
# Keys every node of the graph accepts: the shared ``/**`` keys and the graph's own (declared
# by the node base class, not by a core), plus rclpy's QoS override namespace.
GRAPH_KEYS = ('dt', 'mode', 'use_sim_time', 'duration', 'stall_timeout', 'startup_timeout',
              'expected_nodes', 'latency_report', 'clock_decimation', 'loop', 'output',
              'progress_period', 'flow_control_topic', 'max_lead_steps', 'codec')
QOS_OVERRIDES_PREFIX = 'qos_overrides.'


class ParamFileError(ValueError):
    """A parameter file that is missing or malformed; the message names the cause."""


def _flatten(prefix, value, out):
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f'{prefix}.{key}' if prefix else str(key), sub, out)
    else:
        out[prefix] = value


def _parse_yaml(text):
    """``yaml.safe_load`` through libyaml's parser when PyYAML has it (the same constructor,
    so the same values, ~8x faster: a campaign parses one case per flight); on an error the
    pure-Python parser decides, so its message is the one shown."""
    try:
        return yaml.load(text, Loader=_FAST_LOADER)
    except yaml.YAMLError:
        return yaml.safe_load(text)


def read_param_blocks(path):
    """Return ``{node_name_or_/**: {flat_param: value}}`` exactly as written in the file."""
    if not os.path.isfile(path):
        raise ParamFileError(f'parameter file not found: {path}')
    with open(path, encoding='utf-8') as stream:
        text = stream.read()
    try:
        document = _parse_yaml(text)
    except yaml.YAMLError as err:
        raise ParamFileError(f'parameter file {path} is not valid YAML: {err}') from None
    if document is None:
        document = {}
    if not isinstance(document, dict):
        raise ParamFileError(f'parameter file {path}: top level must be a mapping of node names')
    blocks = {}
    for node_name, block in document.items():
        if not isinstance(block, dict) or 'ros__parameters' not in block:
            raise ParamFileError(
                f'parameter file {path}: node {node_name!r} needs a "ros__parameters:" mapping')
        params = block['ros__parameters'] or {}
        if not isinstance(params, dict):
            raise ParamFileError(
                f'parameter file {path}: {node_name}.ros__parameters must be a mapping')
        flat = {}
        _flatten('', params, flat)
        blocks[str(node_name).lstrip('/') if node_name != WILDCARD else WILDCARD] = flat
    return blocks


def load_param_file(path):
    """Return ``{node_name: params}`` with the ``/**`` block merged into every node's block."""
    blocks = read_param_blocks(path)
    shared = blocks.pop(WILDCARD, {})
    merged = {name: {**shared, **params} for name, params in blocks.items()}
    merged[WILDCARD] = dict(shared)
    return merged


def node_params(params_by_node, node_name):
    """Parameters of one node (the ``/**`` keys alone when the node has no block)."""
    return params_by_node.get(node_name, params_by_node.get(WILDCARD, {}))


def require_number(params, key, *, minimum=None, strictly_positive=False, where=''):
    """Fetch a numeric parameter with a clear error naming it when missing or invalid."""
    label = f'{where}.{key}' if where else key
    if key not in params:
        raise ParamFileError(f'missing parameter {label}')
    value = params[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamFileError(f'parameter {label} must be a number, got {value!r}')
    value = float(value)
    if value != value or value in (float('inf'), float('-inf')):
        raise ParamFileError(f'parameter {label} must be finite, got {value!r}')
    if strictly_positive and value <= 0.0:
        raise ParamFileError(f'parameter {label} must be > 0, got {value!r}')
    if minimum is not None and value < minimum:
        raise ParamFileError(f'parameter {label} must be >= {minimum}, got {value!r}')
    return value


class UnknownParameterError(ParamFileError):
    """A key (or node block) that nothing declares, typically a typo; names the closest."""


# Characters a typist or a font confuses: substituting one for the other is half an edit.
_CONFUSABLE = ({'l', '1', 'i'}, {'o', '0'}, {'s', '5'}, {'-', '_'}, {'.', '_'})


def _substitution_cost(a, b):
    if a == b:
        return 0.0
    return 0.5 if any(a in group and b in group for group in _CONFUSABLE) else 1.0


def edit_distance(a, b):
    """Levenshtein distance of ``a`` and ``b``, case-blind, confusable characters 0.5."""
    a, b = a.lower(), b.lower()
    previous = [float(j) for j in range(len(b) + 1)]
    for i, char_a in enumerate(a, 1):
        current = [float(i)]
        for j, char_b in enumerate(b, 1):
            current.append(min(previous[j] + 1.0, current[j - 1] + 1.0,
                               previous[j - 1] + _substitution_cost(char_a, char_b)))
        previous = current
    return previous[-1]


def closest_name(name, known):
    """The declared name closest to ``name``, or None when none is close.

    Closest by `edit_distance` (so ``kl`` -> ``k1``, not ``k``), ties broken by difflib's
    similarity ratio; a name further than a third of its length (at least 2 edits) away is
    not offered.
    """
    name = str(name)
    limit = max(2.0, len(name) / 3.0)
    scored = [(edit_distance(name, str(k)),
               -difflib.SequenceMatcher(None, name, str(k)).ratio(), str(k)) for k in known]
    scored = [entry for entry in scored if entry[0] <= limit]
    return min(scored)[2] if scored else None


def _did_you_mean(name, known):
    closest = closest_name(name, known)
    return f' (did you mean {closest!r}?)' if closest else ''


def check_known_keys(block, known, where, allowed_prefixes=()):
    """Raise `UnknownParameterError` for the first key of ``block`` that is not declared.

    Parameters
    ----------
    block : dict or iterable of str
        The flat keys given (``{key: value}`` as `load_param_file` returns a node's block).
    known : iterable of str
        Every key the consumer declares (its defaults' keys plus shared keys).
    where : str
        Label for the message: the node name or ``file: node``.
    allowed_prefixes : sequence of str
        Key prefixes accepted without a declaration (e.g. ``qos_overrides.``).

    The message is one line: ``unknown parameter outer_controller.kl (did you mean 'k1'?)``.
    """
    known = set(known)
    for key in sorted(block):
        if key in known or key.startswith(tuple(allowed_prefixes)):
            continue
        raise UnknownParameterError(
            f'unknown parameter {where}.{key}{_did_you_mean(key, known)}')


def check_known_nodes(blocks, known_nodes, where):
    """Raise `UnknownParameterError` for a node block that no node of the graph reads."""
    known = set(known_nodes) | {WILDCARD}
    for name in sorted(blocks):
        if name not in known:
            raise UnknownParameterError(
                f'{where}: unknown node block {name!r}{_did_you_mean(name, known - {WILDCARD})}')


def with_defaults(declared, block):
    """The node's effective flat parameters: its declared defaults overridden by ``block``."""
    return {**declared, **block}
