"""Declare a core's parameters on a node and hand them to the core's ``from_params``.

The cores validate their own parameters (``from_params(flat_dict)``, the same call the
reference loop makes on the blocks of ``rlv_common.core.params.load_param_file``). A node
therefore declares every key its core reads, builds the same flat dict from the declared
values and calls the same builder, so a bad value is rejected by the same check, at start-up,
with a message naming the parameter.

Which keys: those of the node's block in the default parameter file (the installed
``share/rlv_bringup/config/paper.yaml``, which also provides the defaults) plus every key the
node was given (``--params-file`` / ``-p``). Descriptions come from `DESCRIPTIONS` (keys not
listed there point to docs/scenarios.md, where every value is documented).
"""
import os
import sys

from rcl_interfaces.msg import ParameterDescriptor

from rlv_common.core import params as params_mod
from rlv_common.node_main import ParameterValueError

DEFAULTS_PACKAGE = 'rlv_bringup'
DEFAULTS_FILE = 'paper.yaml'

# Shared keys of the /** block and the node graph's own keys are declared by the nodes.
GRAPH_KEYS = ('dt', 'mode', 'use_sim_time', 'duration', 'stall_timeout', 'startup_timeout',
              'expected_nodes', 'latency_report', 'clock_decimation', 'loop', 'output',
              'progress_period', 'flow_control_topic', 'max_lead_steps', 'codec')

DESCRIPTIONS = {
    'law': 'control law: proposed (eqs. 24/41) or compared (law of [1])',
    'k': 'sliding-surface gain k of eq. (21)/(39) [1/s]',
    'k1': 'super-twisting gain k1 of eq. (23)/(40) (s/|s|^0.5 term)',
    'k2': 'super-twisting gain k2 of eq. (23)/(40) (linear term)',
    'k3': 'super-twisting gain k3 of eq. (23)/(40) (integral of sign term)',
    'k4': 'super-twisting gain k4 of eq. (23)/(40) (integral linear term)',
    'gamma': 'exponent gamma of the terminal surface (21)/(39) (0 < gamma < 1 in theory)',
    'epsilon': 'boundary layer of sn^gamma near s = 0 [rad or rad/s]',
    'inertia': 'diagonal of J0 [kg m^2] (Sec. V)',
    'torque_limit': 'per-axis actuator limit [N m] (.inf: none)',
    'use_rate_command_derivative': 'feed d omega_c/dt forward in eq. (41)',
    'anti_windup': 'freeze the super-twisting integrators while the torque saturates',
    'seso.beta_1': 'SESO gain beta_1 of eq. (5)/(15)',
    'seso.beta_2': 'SESO gain beta_2 of eq. (5)/(15)',
    'seso.a': 'sigmoid parameter a (E11a) of eq. (8)',
    'seso.b': 'sigmoid parameter b (E11b) of eq. (8)',
    'steso.beta_z1': 'STESO gain beta_z1 of eq. (42)',
    'steso.beta_z2': 'STESO gain beta_z2 of eq. (42)',
    'steso.beta_z3': 'STESO gain beta_z3 of eq. (42)',
    'steso.beta_z4': 'STESO gain beta_z4 of eq. (42)',
    'steso.a': 'STESO exponent a of eq. (42)',
}


def default_param_file():
    """Path of the installed default parameter file, or None when it is not installed."""
    try:
        from ament_index_python.packages import get_package_share_directory
        share = get_package_share_directory(DEFAULTS_PACKAGE)
    except Exception:  # noqa: BLE001 - no ament index or package: look in the prefix
        share = os.path.join(sys.prefix, 'share', DEFAULTS_PACKAGE)
    path = os.path.join(share, 'config', DEFAULTS_FILE)
    return path if os.path.isfile(path) else None


def default_block(node_name):
    """The node's flat parameter block of the default file (``{}`` without one)."""
    path = default_param_file()
    if path is None:
        return {}
    blocks = params_mod.load_param_file(path)
    return dict(blocks.get(node_name, {}))


def _given_keys(node):
    """Keys given to the node (--params-file, -p), as rclpy resolved them for its name."""
    return {name: param.value for name, param in node._parameter_overrides.items()}


def declare_core_parameters(node, defaults=None, prefixes=None, exclude=GRAPH_KEYS):
    """Declare the node's core parameters; return them as the flat dict ``from_params`` reads.

    The dict is the node's block as `rlv_common.core.params.load_param_file` returns it to
    the reference loop: the core keys plus the shared ``dt`` and ``use_sim_time``.

    Parameters
    ----------
    node : rclpy.node.Node
        A node that has already declared ``dt``.
    defaults : dict, optional
        ``{key: default}`` of the core (e.g. its ``PARAMETER_DEFAULTS``); default: the node's
        block of the installed default parameter file.
    prefixes : sequence of str, optional
        Only keys starting with one of these (e.g. ``('seso.', 'inertia')``); default all.
    exclude : sequence of str
        Keys declared elsewhere by the node (the graph's own).
    """
    if defaults is None:
        defaults = default_block(node.get_name())
    given = _given_keys(node)
    names = [name for name in {**defaults, **given}
             if name not in exclude and not node.has_parameter(name)
             and not name.startswith('qos_overrides')
             and (prefixes is None or name.startswith(tuple(prefixes)))]
    flat = {}
    for name in sorted(names):
        description = DESCRIPTIONS.get(name, f'{name}: see docs/scenarios.md')
        descriptor = ParameterDescriptor(description=description, read_only=True,
                                         dynamic_typing=True)
        default = defaults.get(name, given.get(name))
        value = node.declare_parameter(name, default, descriptor).value
        flat[name] = list(value) if isinstance(value, (tuple, list)) or hasattr(
            value, 'tolist') else value
    flat['dt'] = node.get_parameter('dt').value
    flat['use_sim_time'] = node.get_parameter('use_sim_time').value
    return flat


def build_core(node, builder, flat, what):
    """Call ``builder(flat)``; turn its ValueError/KeyError into a `ParameterValueError`."""
    try:
        return builder(flat)
    except KeyError as err:
        raise ParameterValueError(
            f'{node.get_name()}: missing parameter {err.args[0]!r} for the {what}') from None
    except (ValueError, TypeError) as err:
        raise ParameterValueError(
            f'{node.get_name()}: invalid parameter for the {what}: {err}') from None
