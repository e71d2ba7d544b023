"""Guidance command node (``rlv_guidance``): attitude command Omega_d and its rate.

Inputs of step k: ``/rlv/state/odometry`` (launch-frame position, q_LB, body-frame velocity)
and ``/rlv/state/flight_condition`` (Mach). Pipelined (docs/node-graph.md): on the inputs of
step 0 it resets the core and publishes the command of step 0; on the inputs of every step k
it advances the core (``Guidance.update``) and publishes the command of step k + 1, so the
guidance is off the critical path of the lockstep loop.
"""
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rlv_common import topics
from rlv_common.conversions import LAUNCH_FRAME
from rlv_common.core.jit import warm_up
from rlv_common.node_main import main as node_main
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.reactive import ReactiveNode

from rlv_guidance.core import guidance as guidance_core


class GuidanceNode(ReactiveNode):
    """Thin wrapper of `rlv_guidance.core.guidance.Guidance`."""

    def __init__(self, node_name=topics.GUIDANCE, **kwargs):
        super().__init__(node_name, **kwargs)
        flat = declare_core_parameters(self, guidance_core.PARAMETER_DEFAULTS)
        config = build_core(self, guidance_core.GuidanceConfig.from_params, flat, 'guidance')
        self.guidance = build_core(self, guidance_core.Guidance, config, 'guidance')
        warm_up(guidance_core.Guidance.warm_up_step, self.guidance, self.dt)
        self._publish_command = self.vector_publisher(topics.ATTITUDE_COMMAND, LAUNCH_FRAME)
        self._publish_rate = self.vector_publisher(topics.ATTITUDE_COMMAND_RATE, LAUNCH_FRAME)
        self._reset_done = False
        self.setup_inputs([(topics.ODOMETRY, Odometry),
                           (topics.FLIGHT_CONDITION, Vector3Stamped)])

    def _publish(self, step):
        command, command_rate = self.guidance.command
        self._publish_command(step, command)
        self._publish_rate(step, command_rate)

    def on_step(self, step, values):
        (_, position, q_lb, velocity, _), flight_condition = values
        mach = flight_condition[0]
        if not self._reset_done:
            # Step 0 (or the first step seen in real time): the core starts from this state.
            self.guidance.reset(mach, position, q_lb, velocity)
            self._reset_done = True
            self._publish(step)
        self.guidance.update(mach, position, q_lb, velocity, self.dt)
        self._publish(step + 1)


def main(args=None):
    node_main(GuidanceNode, args)


if __name__ == '__main__':
    main()
