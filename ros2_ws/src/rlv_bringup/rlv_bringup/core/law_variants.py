"""The controller law variants of docs/controllers.md as parameter overrides of a scenario.

Each variant is ``(scenario, {block: {key: value}})``: the overrides are set on the
resolved parameters of the scenario (as a campaign file's ``set:`` does), so every variant
runs through the same parameter validation, the same nodes and the same reference loop.
"""
import copy

from rlv_bringup.core import scenarios

# name -> (scenario, overrides). The first is the shipped configuration.
VARIANTS = {
    'proposed': ('proposed', {}),
    'implicit_h1': ('proposed', {'outer_controller': {'implicit_horizon': 1.0}}),
    'outer_h4': ('proposed', {'outer_controller': {'implicit_horizon': 4.0}}),
    'explicit': ('proposed', {'outer_controller': {'discretization': 'explicit'},
                              'inner_controller': {'discretization': 'explicit'}}),
    'explicit_command_filter': ('proposed', {
        'outer_controller': {'discretization': 'explicit',
                             'rate_command_derivative': 'command_filter'},
        'inner_controller': {'discretization': 'explicit'}}),
    'explicit_levant': ('proposed', {
        'outer_controller': {'discretization': 'explicit', 'rate_command_derivative': 'levant'},
        'inner_controller': {'discretization': 'explicit'}}),
    'command_filter': ('proposed', {
        'outer_controller': {'rate_command_derivative': 'command_filter'}}),
    'levant': ('proposed', {'outer_controller': {'rate_command_derivative': 'levant'}}),
    'acceleration_limit': ('proposed', {'outer_controller': {'shaping': 'acceleration_limit'}}),
    'no_acceleration_limit': ('proposed', {'outer_controller': {'shaping': 'none'}}),
    'linear': ('linear', {}),
    'linear_deadbeat_gains': ('linear', {'outer_controller': {'k': 25.0},
                                         'inner_controller': {'k': 100.0}}),
    'compared': ('compared', {}),
}


def variant_spec(name, duration_s, gains=None):
    """The `RunSpec` of variant ``name`` (see `VARIANTS`) for ``duration_s`` seconds."""
    scenario, overrides = VARIANTS[name]
    spec = scenarios.resolve(scenario, gains=gains, duration_s=duration_s)
    params = copy.deepcopy(spec.params)
    for block, values in overrides.items():
        params[block].update(values)
    scenarios.check_values(params, spec.observer, spec.params_path)
    spec.params.clear()
    spec.params.update(params)
    return spec
