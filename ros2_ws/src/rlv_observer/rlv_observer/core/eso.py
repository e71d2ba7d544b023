"""Common base of the extended state observers (SESO eqs. 5/15, STESO eq. 42).

Executive summary
-----------------
Both observers estimate a state ``z`` whose dynamics are ``dz/dt = model_rate + D`` with a
known part ``model_rate`` and an unknown lumped term ``D`` (Delta f or Delta d of eq. 3):

.. math::

    \\dot{\\hat z}_1 = \\text{model\\_rate} + \\hat z_2 - c_1(E), \\qquad
    \\dot{\\hat z}_2 = -c_2(E), \\qquad E = \\hat z_1 - z

where ``c_1, c_2`` are the observer-specific corrections; they must have the sign of E
(they oppose the estimation error). One :meth:`ExtendedStateObserver.update` is one forward
Euler step from k to k+1, with every right-hand side evaluated at step k.

Initial estimate: :meth:`reset` with ``initial_estimate=None`` (the default) lets the first
:meth:`update` take the measured ``z`` as the initial estimate, so that the run does not start
with an artificial estimation error (documented in docs/observers.md). Before the first
update :attr:`estimate_error_state` is zeros.

Inputs and outputs are float64 arrays of shape ``(dim,)``; dim is 3 (vehicle) or 1 (SISO).
For dim 3 the update runs on plain floats (``update_floats``, subclasses' ``corrections3``);
the NumPy ``corrections`` are the readable reference and serve dim 1.
"""
import math

import numpy as np
from rlv_common.core.vectors import floats3 as _floats3


class ObserverInputError(ValueError):
    """An observer input with the wrong shape or a non-finite value."""


def as_vector(value, dim, name):
    """Return ``value`` as a float64 array of shape ``(dim,)`` or raise naming ``name``."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0 and dim == 1:
        array = array.reshape(1)
    if array.shape != (dim,):
        raise ObserverInputError(f'{name} must have shape ({dim},), got shape {array.shape}')
    if not np.all(np.isfinite(array)):
        raise ObserverInputError(f'{name} must be finite, got {array!r}')
    return array


def check_dt(dt):
    """Validate a step size [s]."""
    try:
        valid = not isinstance(dt, bool) and 0.0 < dt < math.inf
    except TypeError:
        valid = False
    if not valid:
        raise ObserverInputError(f'dt must be a finite step > 0 s, got {dt!r}')
    return float(dt)


class ExtendedStateObserver:
    """Second-order ESO advanced by forward Euler; subclasses define the corrections.

    Parameters
    ----------
    dim : int
        Dimension of z (3 for the vehicle loops, 1 for the SISO test of Sec. V).
    """

    def __init__(self, dim=3):
        if dim not in (1, 3):
            raise ObserverInputError(f'observer dim must be 1 or 3, got {dim!r}')
        self.dim = int(dim)
        self.reset()

    def reset(self, initial_estimate=None, initial_disturbance=None):
        """Restart the observer.

        Parameters
        ----------
        initial_estimate : array_like, shape (dim,), optional
            z_hat at step 0; ``None`` takes the first measurement.
        initial_disturbance : array_like, shape (dim,), optional
            Disturbance estimate at step 0 (default zeros).
        """
        self._initialised = initial_estimate is not None
        z_hat = (np.zeros(self.dim) if initial_estimate is None
                 else as_vector(initial_estimate, self.dim, 'initial_estimate'))
        d_hat = (np.zeros(self.dim) if initial_disturbance is None
                 else as_vector(initial_disturbance, self.dim, 'initial_disturbance'))
        # Plain floats: the per-step path never touches numpy.
        self._z_hat = tuple(z_hat.tolist())
        self._d_hat = tuple(d_hat.tolist())
        self._last_error = (0.0,) * self.dim

    @property
    def last_error(self):
        """Estimation error E = z_hat - z of the last update, shape (dim,)."""
        return np.array(self._last_error)

    @property
    def estimate_error_state(self):
        """Estimate z_hat of the error state (z11_hat / z21_hat), shape (dim,)."""
        return np.array(self._z_hat)

    @property
    def disturbance_estimate(self):
        """Extended state z12_hat / z22_hat: the estimate of Delta f / Delta d, shape (dim,)."""
        return np.array(self._d_hat)

    def corrections(self, error):
        """Return ``(c_1, c_2)`` for the estimation error ``E = z_hat - z``; see subclasses."""
        raise NotImplementedError

    def corrections3(self, e0, e1, e2):
        """:meth:`corrections` of a 3-vector error on floats: two tuples of 3 floats."""
        c1, c2 = self.corrections(np.array((e0, e1, e2)))
        return tuple(c1.tolist()), tuple(c2.tolist())

    def update(self, z_measured, model_rate, dt):
        """Advance the estimates from step k to k+1 (forward Euler).

        Parameters
        ----------
        z_measured : array_like, shape (dim,)
            Measured error state z at step k (z1 = Omega - Omega_d or z2 = omega - omega_d).
        model_rate : array_like, shape (dim,)
            Known part of dz/dt at step k (outer: ``R omega - dOmega_d/dt``; inner:
            ``J0^-1 Phi J0 omega + J0^-1 M - d omega_d/dt``).
        dt : float
            Step [s].

        Returns
        -------
        numpy.ndarray, shape (dim,)
            The disturbance estimate for step k+1.
        """
        if self.dim == 3:
            return np.array(self.update_floats(floats3(z_measured, 'z_measured'),
                                               floats3(model_rate, 'model_rate'),
                                               check_dt(dt)))
        z_measured = as_vector(z_measured, self.dim, 'z_measured')
        model_rate = as_vector(model_rate, self.dim, 'model_rate')
        dt = check_dt(dt)
        if not self._initialised:
            self._z_hat = tuple(z_measured.tolist())
            self._initialised = True
        z_hat, d_hat = np.array(self._z_hat), np.array(self._d_hat)
        error = z_hat - z_measured
        correction_1, correction_2 = self.corrections(error)
        z_hat_next = z_hat + dt * (model_rate + d_hat - correction_1)
        d_hat = d_hat - dt * correction_2
        self._z_hat, self._d_hat = tuple(z_hat_next.tolist()), tuple(d_hat.tolist())
        self._last_error = tuple(error.tolist())
        return d_hat.copy()

    def update_floats(self, z_measured, model_rate, dt):
        """:meth:`update` for dim 3 on validated floats; returns the estimate as a tuple."""
        if not self._initialised:
            self._z_hat = z_measured
            self._initialised = True
        z0, z1, z2 = self._z_hat
        d0, d1, d2 = self._d_hat
        e0, e1, e2 = z0 - z_measured[0], z1 - z_measured[1], z2 - z_measured[2]
        c1, c2 = self.corrections3(e0, e1, e2)
        self._z_hat = (z0 + dt * (model_rate[0] + d0 - c1[0]),
                       z1 + dt * (model_rate[1] + d1 - c1[1]),
                       z2 + dt * (model_rate[2] + d2 - c1[2]))
        self._d_hat = d_hat = (d0 - dt * c2[0], d1 - dt * c2[1], d2 - dt * c2[2])
        self._last_error = (e0, e1, e2)
        return d_hat


def floats3(value, name):
    """Three finite floats from a length-3 sequence, or :class:`ObserverInputError`."""
    return _floats3(value, name, ObserverInputError)

