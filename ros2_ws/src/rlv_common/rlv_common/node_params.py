"""Declare a core's parameters on a node and hand them to the core's ``from_params``.

The cores validate their own parameters (``from_params(flat_dict)``, the same call the
reference loop makes on the blocks of ``rlv_common.core.params.load_param_file``). A node
therefore declares every key its core reads, with the defaults its package declares (e.g.
``rlv_controller.core.parameters.OUTER_CONTROLLER_DEFAULTS``), builds the same flat dict from
the declared values and calls the same builder, so a bad value is rejected by the same
check, at start-up, with a message naming the parameter. A key the node was given
(``--params-file`` / ``-p``) that its declarations do not hold is refused the same way,
naming the closest declared key. Descriptions come from `DESCRIPTIONS` (keys not listed
there point to docs/scenarios.md, where every value is documented).
"""
from rcl_interfaces.msg import ParameterDescriptor

from rlv_common.core import params as params_mod
from rlv_common.core.params import GRAPH_KEYS, QOS_OVERRIDES_PREFIX
from rlv_common.node_main import ParameterValueError

__all__ = ['GRAPH_KEYS', 'DESCRIPTIONS', 'declare_core_parameters', 'build_core']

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
    'steso.beta_1': 'STESO gain beta_z1 of eq. (42)',
    'steso.beta_2': 'STESO gain beta_z2 of eq. (42)',
    'steso.beta_3': 'STESO gain beta_z3 of eq. (42)',
    'steso.beta_4': 'STESO gain beta_z4 of eq. (42)',
    'steso.a': 'STESO exponent a of eq. (42)',
}


def _given_keys(node):
    """Keys given to the node (--params-file, -p), as rclpy resolved them for its name."""
    return {name: param.value for name, param in node._parameter_overrides.items()}


def declare_core_parameters(node, defaults, prefixes=None, exclude=GRAPH_KEYS):
    """Declare the node's core parameters; return them as the flat dict ``from_params`` reads.

    The dict is the node's block as `rlv_common.core.params.load_param_file` returns it to
    the reference loop, with the declared defaults underneath: the core keys plus the shared
    ``dt`` and ``use_sim_time``.

    Parameters
    ----------
    node : rclpy.node.Node
        A node that has already declared ``dt``.
    defaults : dict
        ``{key: default}``: every key the core reads (its package's declarations).
    prefixes : sequence of str, optional
        Only keys starting with one of these (e.g. ``('seso.', 'inertia')``); default all.
    exclude : sequence of str
        Keys declared elsewhere by the node (the graph's own).

    Raises
    ------
    ParameterValueError
        A given key that neither ``defaults`` nor the node's own declarations hold.
    """
    given = _given_keys(node)
    undeclared = [name for name in given if not node.has_parameter(name)]
    try:
        params_mod.check_known_keys(undeclared, set(defaults) | set(exclude), node.get_name(),
                                    allowed_prefixes=(QOS_OVERRIDES_PREFIX,))
    except params_mod.UnknownParameterError as err:
        raise ParameterValueError(str(err)) from None
    names = [name for name in defaults
             if name not in exclude and not node.has_parameter(name)
             and (prefixes is None or name.startswith(tuple(prefixes)))]
    flat = {}
    for name in sorted(names):
        description = DESCRIPTIONS.get(name, f'{name}: see docs/scenarios.md')
        descriptor = ParameterDescriptor(description=description, read_only=True,
                                         dynamic_typing=True)
        value = node.declare_parameter(name, defaults[name], descriptor).value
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
