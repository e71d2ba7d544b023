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
from rlv_common.core.jit import warm_up
from rlv_common.node_main import main as node_main
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.reactive import ReactiveNode

from rlv_observer.core import loops as obs_loops
from rlv_observer.core.factory import inertia_from_params, make_observer, OBSERVER_KINDS
from rlv_observer.core.parameters import INNER_OBSERVER_DEFAULTS, OUTER_OBSERVER_DEFAULTS

LOOPS = ('outer', 'inner')
ZERO3 = (0.0, 0.0, 0.0)


class OuterLoopInputs:
    """The outer loop's inputs of step k and its update (eqs. 5/42)."""

    input_topics = (topics.ATTITUDE, topics.ANGULAR_VELOCITY, topics.EULER_ANGLES,
                    topics.ATTITUDE_COMMAND, topics.ATTITUDE_COMMAND_RATE)
    # Real time: the values that belong together (the plant state).
    trigger = (topics.ATTITUDE, topics.ANGULAR_VELOCITY, topics.EULER_ANGLES)
    estimate_topic = topics.OUTER_ESTIMATE

    def __init__(self, node, flat):
        del node, flat  # the outer loop needs no parameter beyond the observer's gains

    def update(self, observer, values, dt):
        """Advance the observer with the values of step k; the estimate for step k + 1."""
        attitude, angular_velocity, euler_angles, command, command_rate = values
        return obs_loops.outer_observer_update(observer, attitude, angular_velocity,
                                               euler_angles, command, command_rate, dt)


class InnerLoopInputs:
    """The inner loop's inputs of step k and its update (eqs. 15/42); needs J0."""

    input_topics = (topics.ANGULAR_VELOCITY, topics.RATE_COMMAND, topics.RATE_COMMAND_RATE,
                    topics.TORQUE_COMMAND)
    # Real time: the controller chain's outputs of one step.
    trigger = (topics.RATE_COMMAND, topics.RATE_COMMAND_RATE, topics.TORQUE_COMMAND)
    estimate_topic = topics.INNER_ESTIMATE

    def __init__(self, node, flat):
        self.inertia = build_core(node, inertia_from_params, flat, 'inner observer')

    def update(self, observer, values, dt):
        """Advance the observer with the values of step k; the estimate for step k + 1."""
        angular_velocity, rate_command, rate_command_rate, torque = values
        return obs_loops.inner_observer_update(observer, angular_velocity, rate_command,
                                               rate_command_rate, torque, self.inertia, dt)


LOOP_INPUTS = {'outer': OuterLoopInputs, 'inner': InnerLoopInputs}
# The topic tuples of each loop, for the documentation checks.
OUTER_INPUTS, OUTER_TRIGGER = OuterLoopInputs.input_topics, OuterLoopInputs.trigger
INNER_INPUTS, INNER_TRIGGER = InnerLoopInputs.input_topics, InnerLoopInputs.trigger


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
        flat = declare_core_parameters(
            self, INNER_OBSERVER_DEFAULTS if self.loop == 'inner' else OUTER_OBSERVER_DEFAULTS)
        flat = {key: value for key, value in flat.items()
                if not key.startswith(tuple(f'{other}.' for other in OBSERVER_KINDS
                                            if other != kind))}
        self.observer = build_core(self, lambda block: make_observer(kind, block), flat,
                                   f'{kind} observer')
        self.inputs = LOOP_INPUTS[self.loop](self, flat)
        self._publish = self.vector_publisher(self.inputs.estimate_topic)
        warm_up(self.inputs.update, self.observer,
                (ZERO3,) * len(self.inputs.input_topics), self.dt)
        self.setup_inputs([(name, Vector3Stamped) for name in self.inputs.input_topics],
                          trigger=self.inputs.trigger)

    def on_first_input(self, step):
        self._publish(step, self.observer.disturbance_estimate)

    def on_step(self, step, values):
        self._publish(step + 1, self.inputs.update(self.observer, values, self.dt))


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
