"""Observer nodes: ``seso_node`` (SESO, eqs. 5/15) and ``steso_node`` (STESO, eq. 42).

One executable per observer class, each usable for either loop (parameter ``loop``:
``outer`` | ``inner``; node name ``outer_observer`` / ``inner_observer``), so that swapping
observers is swapping nodes. The node reads its own keys (``seso.*`` or ``steso.*``) from the
block of its node name, so one parameter file serves both classes.

Outer loop: inputs of step k ``/rlv/state/attitude``, ``/rlv/state/angular_velocity``,
``/rlv/state/euler_angles``, ``/rlv/guidance/attitude_command``, ``.../attitude_command_rate``;
output ``/rlv/observer/outer/estimate`` (Delta f hat).
Inner loop: inputs ``/rlv/state/angular_velocity``, ``/rlv/control/rate_command``,
``.../rate_command_rate``, ``/rlv/control/torque_command``; output
``/rlv/observer/inner/estimate`` (Delta d hat).

Pipelined: the estimate of step 0 is published on the first state; the estimate of step
k + 1 as soon as the inputs of step k are complete (observers are off the critical path).
"""
import sys

from geometry_msgs.msg import Vector3Stamped

from rlv_common import topics
from rlv_common.node_main import main as node_main
from rlv_common.node_main import ParameterValueError
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.core.jit import warm_up
from rlv_common.reactive import ReactiveNode

OBSERVER_KINDS = ('seso', 'steso')
LOOPS = ('outer', 'inner')
ZERO3 = (0.0, 0.0, 0.0)

OUTER_INPUTS = (topics.ATTITUDE, topics.ANGULAR_VELOCITY, topics.EULER_ANGLES,
                topics.ATTITUDE_COMMAND, topics.ATTITUDE_COMMAND_RATE)
INNER_INPUTS = (topics.ANGULAR_VELOCITY, topics.RATE_COMMAND, topics.RATE_COMMAND_RATE,
                topics.TORQUE_COMMAND)
# Real time: the values that belong together (the plant state; the controller chain).
OUTER_TRIGGER = (topics.ATTITUDE, topics.ANGULAR_VELOCITY, topics.EULER_ANGLES)
INNER_TRIGGER = (topics.RATE_COMMAND, topics.RATE_COMMAND_RATE, topics.TORQUE_COMMAND)


class ObserverNode(ReactiveNode):
    """Thin wrapper of the observer cores and `rlv_observer.core.loops` adapters.

    Parameters
    ----------
    kind : {'seso', 'steso'}
    loop : {'outer', 'inner'}, optional
        Default: the ``loop`` parameter, itself defaulting to the node name's prefix.
    """

    def __init__(self, kind, node_name=None, loop=None, **kwargs):
        if kind not in OBSERVER_KINDS:
            raise ValueError(f'observer kind must be one of {OBSERVER_KINDS}, got {kind!r}')
        super().__init__(node_name or f'{loop or "outer"}_observer', **kwargs)
        default_loop = loop or ('inner' if self.get_name().startswith('inner') else 'outer')
        self.loop = self.declare_choice('loop', default_loop, LOOPS,
                                        'which loop this observer serves')
        self.kind = kind
        from rlv_observer.core import loops as obs_loops
        self._loops = obs_loops
        flat = declare_core_parameters(self)
        flat = {key: value for key, value in flat.items()
                if not key.startswith(tuple(f'{other}.' for other in OBSERVER_KINDS
                                            if other != kind))}
        self.observer = build_core(self, lambda block: make_observer(kind, block), flat,
                                   f'{kind} observer')
        self._first_published = False
        if self.loop == 'outer':
            self._publish = self.vector_publisher(topics.OUTER_ESTIMATE)
            self.on_step = self._outer_step
            warm_up(obs_loops.outer_observer_update, self.observer, *[ZERO3] * 5, self.dt)
            self.setup_inputs([(name, Vector3Stamped) for name in OUTER_INPUTS],
                              trigger=OUTER_TRIGGER)
        else:
            if 'inertia' not in flat:
                raise ParameterValueError(
                    f'{self.get_name()}: missing parameter inertia (J0 diagonal) for the '
                    'inner-loop observer')
            self.inertia = build_core(self, _inertia, flat['inertia'], 'inner observer')
            self._publish = self.vector_publisher(topics.INNER_ESTIMATE)
            self.on_step = self._inner_step
            warm_up(obs_loops.inner_observer_update, self.observer, *[ZERO3] * 4,
                    tuple(self.inertia.tolist()), self.dt)
            self.setup_inputs([(name, Vector3Stamped) for name in INNER_INPUTS],
                              trigger=INNER_TRIGGER)

    def on_first_input(self, step):
        self._publish(step, self.observer.disturbance_estimate)

    def _outer_step(self, step, values):
        attitude, angular_velocity, euler_angles, command, command_rate = values
        estimate = self._loops.outer_observer_update(
            self.observer, attitude, angular_velocity, euler_angles, command, command_rate,
            self.dt)
        self._publish(step + 1, estimate)

    def _inner_step(self, step, values):
        angular_velocity, rate_command, rate_command_rate, torque = values
        estimate = self._loops.inner_observer_update(
            self.observer, angular_velocity, rate_command, rate_command_rate, torque,
            self.inertia, self.dt)
        self._publish(step + 1, estimate)


def make_observer(kind, params):
    """A 3-dimensional SESO (eqs. 5/15) or STESO (eq. 42) from the node's flat block.

    The same construction as the reference loop's (``rlv_bringup.core.closed_loop``).
    """
    from rlv_observer.core import seso, steso
    if kind == 'seso':
        return seso.SESO(seso.SESOGains.from_params(params))
    return steso.STESO(steso.STESOGains.from_params(params))


def _inertia(values):
    import numpy as np
    inertia = np.asarray(values, dtype=float)
    if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or np.any(inertia <= 0.0):
        raise ValueError(f'parameter inertia must be 3 finite values > 0, got {values!r}')
    return inertia


class SESONode(ObserverNode):
    """SESO (eqs. 5, 15) node."""

    def __init__(self, node_name=None, **kwargs):
        super().__init__('seso', node_name, **kwargs)


class STESONode(ObserverNode):
    """STESO (eq. 42) node."""

    def __init__(self, node_name=None, **kwargs):
        super().__init__('steso', node_name, **kwargs)


def seso_main(args=None):
    node_main(SESONode, args)


def steso_main(args=None):
    node_main(STESONode, args)


if __name__ == '__main__':
    # python -m rlv_observer.observer_node [seso|steso] --ros-args ...
    kind = sys.argv.pop(1) if len(sys.argv) > 1 and sys.argv[1] in OBSERVER_KINDS else 'seso'
    (seso_main if kind == 'seso' else steso_main)()
