"""Errors and the cheap input checks of the controllers' per-step path."""

from rlv_common.core.vectors import floats3 as _floats3
from rlv_common.core.vectors import step_size as _step_size

LAWS = ('proposed', 'compared', 'linear')
DISCRETIZATIONS = ('implicit', 'explicit')
RATE_COMMAND_DERIVATIVES = ('backward_difference', 'command_filter', 'levant')
SHAPINGS = ('acceleration_limit', 'none', 'shaped_reference')


class ControllerInputError(ValueError):
    """A controller input with the wrong shape, a non-finite value or a bad parameter."""


class UnknownLawError(ControllerInputError):
    """A control law name other than 'proposed', 'compared' or 'linear'."""


class SingularKinematicsError(ControllerInputError):
    """The attitude kinematics matrix R of eq. (3) cannot be inverted."""


def check_law(law):
    """Return ``law`` if it is one of :data:`LAWS`, else raise :class:`UnknownLawError`."""
    if law not in LAWS:
        raise UnknownLawError(f'unknown control law {law!r}; expected one of {LAWS}')
    return law


def check_discretization(name):
    """Return ``name`` if it is one of :data:`DISCRETIZATIONS`, else raise."""
    if name not in DISCRETIZATIONS:
        raise ControllerInputError(
            f'unknown discretization {name!r}; expected one of {DISCRETIZATIONS}')
    return name


def floats3(value, name):
    """Three finite floats from a length-3 sequence, or :class:`ControllerInputError`."""
    return _floats3(value, name, ControllerInputError)


def check_dt(dt):
    """A finite step > 0 [s] as a float, or :class:`ControllerInputError`."""
    return _step_size(dt, ControllerInputError)
