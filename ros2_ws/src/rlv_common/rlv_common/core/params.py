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
"""
import os

import yaml

WILDCARD = '/**'


class ParamFileError(ValueError):
    """A parameter file that is missing or malformed; the message names the cause."""


def _flatten(prefix, value, out):
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f'{prefix}.{key}' if prefix else str(key), sub, out)
    else:
        out[prefix] = value


def read_param_blocks(path):
    """Return ``{node_name_or_/**: {flat_param: value}}`` exactly as written in the file."""
    if not os.path.isfile(path):
        raise ParamFileError(f'parameter file not found: {path}')
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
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
