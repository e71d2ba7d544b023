"""Inner-loop controller node (``inner_controller``): saturated control torque M.

Inputs of step k: ``/rlv/state/angular_velocity``, ``/rlv/control/rate_command``,
``.../rate_command_rate``, ``/rlv/observer/inner/estimate``. Outputs stamped k:
``/rlv/control/torque_command`` (saturated, what the plant applies) and
``/rlv/control/torque_demand`` (before saturation, for the summary). Law and gains from the
node's parameter block (``law: proposed`` eq. 41 as corrected in docs/errata.md, or
``compared``). The last node of the critical path plant -> outer -> inner -> plant.
"""
import math

from geometry_msgs.msg import Vector3Stamped
from rlv_common import topics
from rlv_common.core.jit import warm_up
from rlv_common.node_main import main as node_main
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.reactive import ReactiveNode

from rlv_controller.core import loops as ctrl_loops
from rlv_controller.core.gains import InnerControllerGains
from rlv_controller.core.inner_law import InnerLoopController
from rlv_controller.core.loop_base import deadbeat_line
from rlv_controller.core.parameters import INNER_CONTROLLER_DEFAULTS

INPUTS = (topics.ANGULAR_VELOCITY, topics.RATE_COMMAND, topics.RATE_COMMAND_RATE,
          topics.INNER_ESTIMATE)
REALTIME_TRIGGER = (topics.RATE_COMMAND, topics.RATE_COMMAND_RATE)
_NAN3 = (math.nan, math.nan, math.nan)
ZERO3 = (0.0, 0.0, 0.0)


class InnerControllerNode(ReactiveNode):
    """Thin wrapper of `rlv_controller.core.loops.inner_control_step`."""

    def __init__(self, node_name=topics.INNER_CONTROLLER, **kwargs):
        super().__init__(node_name, **kwargs)
        flat = declare_core_parameters(self, INNER_CONTROLLER_DEFAULTS)
        self.controller = build_core(
            self, lambda block: InnerLoopController(InnerControllerGains.from_params(block)),
            flat, 'inner-loop controller')
        warm_up(ctrl_loops.inner_control_step, self.controller, *[ZERO3] * 4, self.dt)
        self._publish_torque = self.vector_publisher(topics.TORQUE_COMMAND)
        self._publish_demand = self.vector_publisher(topics.TORQUE_DEMAND)
        self.add_done_listener(self._log_deadbeat_fraction)
        self.setup_inputs([(name, Vector3Stamped) for name in INPUTS],
                          trigger=REALTIME_TRIGGER)

    def _log_deadbeat_fraction(self, _node=None):
        self.get_logger().info(deadbeat_line('inner loop', self.controller.deadbeat_fraction))

    def on_step(self, step, values):
        angular_velocity, rate_command, rate_command_rate, estimate = values
        torque = ctrl_loops.inner_control_step(
            self.controller, angular_velocity, rate_command, rate_command_rate, estimate,
            self.dt)
        self._publish_torque(step, torque)
        # Diagnostic only (never fed back): the torque before the actuator limit.
        self._publish_demand(step, getattr(self.controller, 'last_unsaturated_torque', _NAN3))


def main(args=None):
    node_main(InnerControllerNode, args)


if __name__ == '__main__':
    main()
