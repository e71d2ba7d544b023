"""The compared controller: a conventional multivariable super-twisting law (s = e).

Executive summary
-----------------
The paper compares its scheme with "the controller of [1]" combined with the STESO (Sec. V);
[1] is not available, so the compared law is the conventional multivariable super-twisting
algorithm of Nagesh and Edwards (the paper's ref. [26]) on the plain sliding variable
``s = e`` (docs/controllers.md states this assumption):

.. math::

    \\text{outer: } \\omega_c = R^{-1}\\left[\\dot\\Omega_d - k_1\\frac{s}{\\|s\\|^{1/2}} - k_2 s
        - \\widehat{\\Delta f} + \\chi\\right], \\quad s = e_\\Omega

    \\text{inner: } M = J_0\\left[-J_0^{-1}\\Phi J_0\\omega + \\dot\\omega_d
        - k_{\\omega1}\\frac{s_\\omega}{\\|s_\\omega\\|^{1/2}} - k_{\\omega2}s_\\omega
        - \\widehat{\\Delta d} + \\chi_\\omega\\right], \\quad s_\\omega = e_\\omega

    \\dot\\chi = -k_3\\frac{s}{\\|s\\|} - k_4 s

It is the proposed law (24)/(41) without the integral fast-terminal term of (21)/(39): the
same gains k1..k4 and epsilon, the same disturbance compensation, feed-forward, torque limit
and anti-windup, so that the comparison is fair and un-weakened. ``k`` and ``gamma`` are read
(same parameter keys) but have no effect. The controllers are
``OuterLoopController(gains, law='compared')`` etc. on ``sliding.PlainSurface``; this module
provides two convenience constructors.
"""
from .inner_law import InnerLoopController
from .outer_law import OuterLoopController


def compared_outer_controller(gains):
    """``OuterLoopController(gains, law='compared')``."""
    return OuterLoopController(gains, law='compared')


def compared_inner_controller(gains, inertia_diag=None, torque_limit=None):
    """``InnerLoopController(gains, inertia_diag, torque_limit, law='compared')``."""
    return InnerLoopController(gains, inertia_diag, torque_limit, law='compared')
