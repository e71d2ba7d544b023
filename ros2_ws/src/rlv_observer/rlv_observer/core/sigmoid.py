"""Sigmoid function of the SESO and its derivative, Sec. III-A and eq. (8) of Mu et al. (2019).

Executive summary
-----------------
.. math::

    \\mathrm{sigm}(x; a, b) = a\\left[(1 + e^{-b x})^{-1} - \\tfrac12\\right]
                          = \\tfrac{a}{2}\\tanh\\left(\\tfrac{b x}{2}\\right)

    \\frac{d\\,\\mathrm{sigm}}{dx} = \\frac{b}{a}\\left(\\frac{a^2}{4} - \\mathrm{sigm}^2\\right)
    \\qquad (8)

The ``tanh`` form is algebraically identical to the printed logistic form and never
overflows: ``exp(-b x)`` overflows for ``b x < -709`` while ``tanh`` saturates cleanly.

Properties (tested): odd, strictly increasing, bounded in ``(-a/2, a/2)``, slope ``a b / 4``
at 0. ``a`` (E11a in the paper) sets the output bound, ``b`` (E11b) the steepness.

Inputs may be scalars or arrays; ``a`` and ``b`` broadcast against ``x`` (per-axis gains).
"""
import numpy as np

_TANH_SATURATED = 40.0


def _check_shape_params(a, b):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f'sigmoid parameter a must be finite and > 0, got {a!r}')
    if not np.all(np.isfinite(b)) or np.any(b <= 0.0):
        raise ValueError(f'sigmoid parameter b must be finite and > 0, got {b!r}')
    return a, b


def sigm(x, a, b):
    """Sigmoid ``a[(1 + exp(-b x))^-1 - 0.5]`` of Sec. III-A, numerically stable.

    Parameters
    ----------
    x : float or array_like
        Argument (the estimation error E11 or E21 in the SESO).
    a : float or array_like, > 0
        Amplitude E11a; the output lies in ``(-a/2, a/2)``.
    b : float or array_like, > 0
        Steepness E11b; the slope at 0 is ``a b / 4``.

    Returns
    -------
    float or numpy.ndarray
        Same shape as the broadcast of ``x``, ``a``, ``b``.
    """
    a, b = _check_shape_params(a, b)
    # 1/(1+e^-u) - 1/2 == tanh(u/2)/2. Clipping |b x / 2| at 40 (tanh(40) == 1.0 in
    # float64) keeps b * x from overflowing for huge x without changing any result.
    x = np.clip(np.asarray(x, dtype=float), -_TANH_SATURATED / (0.5 * b),
                _TANH_SATURATED / (0.5 * b))
    return 0.5 * a * np.tanh(0.5 * b * x)


def sigm_derivative(x, a, b):
    """Derivative of :func:`sigm` in the form of eq. (8): ``(b/a)(a^2/4 - sigm^2)``.

    Parameters
    ----------
    x, a, b : float or array_like
        As in :func:`sigm`.

    Returns
    -------
    float or numpy.ndarray
        ``d sigm / dx``, in ``(0, a b / 4]``.
    """
    a, b = _check_shape_params(a, b)
    value = sigm(x, a, b)
    return (b / a) * (0.25 * a * a - value * value)
