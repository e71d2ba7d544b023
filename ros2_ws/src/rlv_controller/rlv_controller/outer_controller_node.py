"""Outer-loop controller node (``outer_controller``): body-rate command omega_c.

Inputs of step k: ``/rlv/state/attitude``, ``/rlv/state/euler_angles``,
``/rlv/guidance/attitude_command``, ``.../attitude_command_rate``,
``/rlv/observer/outer/estimate``. Outputs stamped k: ``/rlv/control/rate_command`` and
``/rlv/control/rate_command_rate``. The law (``law: proposed`` eq. 24, or ``compared``) and
the gains come from the node's parameter block. On the critical path: it runs as soon as the
plant state of step k arrives (the other inputs of step k were published one step ahead).
"""
from geometry_msgs.msg import Vector3Stamped
from rlv_common import topics
from rlv_common.core.jit import warm_up
from rlv_common.node_main import main as node_main
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.reactive import ReactiveNode

from rlv_controller.core import loops as ctrl_loops
from rlv_controller.core.gains import OuterControllerGains
from rlv_controller.core.loop_base import deadbeat_line
from rlv_controller.core.outer_law import OuterLoopController
from rlv_controller.core.parameters import OUTER_CONTROLLER_DEFAULTS

ZERO3 = (0.0, 0.0, 0.0)

INPUTS = (topics.ATTITUDE, topics.EULER_ANGLES, topics.ATTITUDE_COMMAND,
          topics.ATTITUDE_COMMAND_RATE, topics.OUTER_ESTIMATE)
REALTIME_TRIGGER = (topics.ATTITUDE, topics.EULER_ANGLES)


class OuterControllerNode(ReactiveNode):
    """Thin wrapper of `rlv_controller.core.loops.outer_control_step`."""

    def __init__(self, node_name=topics.OUTER_CONTROLLER, **kwargs):
        super().__init__(node_name, **kwargs)
        flat = declare_core_parameters(self, OUTER_CONTROLLER_DEFAULTS)
        self.controller = build_core(
            self, lambda block: OuterLoopController(OuterControllerGains.from_params(block)),
            flat, 'outer-loop controller')
        warm_up(ctrl_loops.outer_control_step, self.controller, *[ZERO3] * 5, self.dt)
        self._publish_rate = self.vector_publisher(topics.RATE_COMMAND)
        self._publish_rate_rate = self.vector_publisher(topics.RATE_COMMAND_RATE)
        self.add_done_listener(self._log_deadbeat_fraction)
        self.setup_inputs([(name, Vector3Stamped) for name in INPUTS],
                          trigger=REALTIME_TRIGGER)

    def _log_deadbeat_fraction(self, _node=None):
        self.get_logger().info(deadbeat_line('outer loop', self.controller.deadbeat_fraction))

    def on_step(self, step, values):
        attitude, euler_angles, command, command_rate, estimate = values
        rate_command, rate_command_rate = ctrl_loops.outer_control_step(
            self.controller, attitude, euler_angles, command, command_rate, estimate, self.dt)
        self._publish_rate(step, rate_command)
        self._publish_rate_rate(step, rate_command_rate)


def main(args=None):
    node_main(OuterControllerNode, args)


if __name__ == '__main__':
    main()
