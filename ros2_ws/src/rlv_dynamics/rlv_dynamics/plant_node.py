"""Plant simulator node (``rlv_plant``): the 6-DOF truth model on the node graph.

Lockstep (default, docs/node-graph.md): the plant owns simulated time. It publishes
``/clock`` and the state of step k (stamped t_k = k dt: the measured attitude, rates and
Euler angles on ``/rlv/state/*``, the truth on ``/rlv/truth/attitude`` and
``angular_velocity``; docs/realism.md), waits for the torque stamped t_k, publishes the
truth lumped terms and the applied torque of step k, integrates to k+1 (RK4, torque held) and
publishes the next state. It starts only when every expected node is in the graph and every
input of the pipeline has a publisher (and, when recorded, the launcher's start gate exists:
the recorder has matched every publisher), within ``startup_timeout``, and it ends the run
with an error naming the missing topic when no torque came for ``stall_timeout`` seconds of
wall time. It holds the state of step k back while a flow-controlled reader (the monitor,
the recorder) is more than its window behind. The step index, hold-back and release, and the
real-time statistics are `rlv_common.core.stepping` (no ROS); this node wires them to topics.

Real time: the plant steps on a 100 Hz wall-clock timer with a zero-order hold of the latest
torque, measures the state-to-torque latency of every step and records every step whose
torque missed its deadline or whose tick came late (``latency_report`` JSON).

A torque that is not finite is rejected, reported and never integrated: in lockstep the run
ends with exit code 4; in real time the previous torque is held and the rejection counted.
"""
import json
import os
import time

from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
import numpy as np
from rlv_common import cdr, topics
from rlv_common import conversions as conv
from rlv_common.core import stepping
from rlv_common.lockstep import check_mode, LOCKSTEP, Watchdog
from rlv_common.node_main import EXIT_NON_FINITE, EXIT_STALLED, GraphNode, ParameterValueError
from rlv_common.node_main import main as node_main
from rlv_common.node_params import build_core, declare_core_parameters
from rlv_common.qos import CLOCK_QOS, DATA_QOS, MAX_LEAD_STEPS
from rosgraph_msgs.msg import Clock

from rlv_dynamics.core import plant as plant_core

# Inputs the pipeline needs before step 0 can complete (a publisher each).
PIPELINE_TOPICS = (topics.ATTITUDE_COMMAND, topics.ATTITUDE_COMMAND_RATE,
                   topics.OUTER_ESTIMATE, topics.INNER_ESTIMATE, topics.RATE_COMMAND,
                   topics.RATE_COMMAND_RATE, topics.TORQUE_COMMAND)
CLOCK_DECIMATION = topics.CLOCK_DECIMATION


def flight_condition(out):
    """(Mach, dynamic pressure [Pa], altitude [m]) of a `PlantOutputs`."""
    return (out.mach, out.dynamic_pressure, out.altitude)


def flight_path(out):
    """(speed [m/s], flight-path angle theta, velocity bank gamma_v [rad])."""
    return (out.speed, out.flight_path_angle, out.bank_angle)


class PlantNode(GraphNode):
    """The truth model behind ROS topics; see the module docstring."""

    def __init__(self, node_name=topics.PLANT, **kwargs):
        super().__init__(node_name, **kwargs)
        self._declare_graph_parameters()
        flat = declare_core_parameters(self, plant_core.PARAMETER_DEFAULTS)
        config = build_core(self, plant_core.PlantConfig.from_params, flat, 'plant model')
        self.plant = build_core(self, plant_core.RLVPlant, config, 'plant model')
        self.stepper = stepping.PlantStepper(self.steps, stepping.FlowWindow(self._windows()))
        self._make_publishers()
        raw = self.codec == cdr.CODEC_STRUCT
        self._decode = cdr.decode_vector if raw else conv.vector_from_msg
        self.create_subscription(Vector3Stamped, topics.TORQUE_COMMAND, self._on_torque,
                                 DATA_QOS, raw=raw)
        if self.flow_topic:
            self.create_subscription(Vector3Stamped, self.flow_topic, self._on_flow, DATA_QOS,
                                     raw=raw)
        if self.recorder_topic:
            self.create_subscription(Vector3Stamped, self.recorder_topic, self._on_recorder,
                                     DATA_QOS, raw=raw)
        self._startup_deadline = time.monotonic() + self.startup_timeout
        self._watchdog = Watchdog(self.stall_timeout)
        self._startup_timer = self.create_wall_timer(0.02, self._try_start)
        self.create_wall_timer(0.25, self._check_progress)
        self._rt = stepping.RealTimeStats(self.dt) if self.mode != LOCKSTEP else None
        self._held_torque = np.zeros(3)
        self._held_step = -1
        self.rejected = 0
        self.t_start = None

    # -- set-up -----------------------------------------------------------------------------
    def _declare_graph_parameters(self):
        self.declare_time_base()
        check_mode(self.mode)
        if self.steps < 1:
            raise ParameterValueError(f'{self.get_name()}: parameter duration must be >= dt')
        self.declare_stall_timeouts('lockstep: wall time without a torque before the run '
                                    'ends with an error [s]')
        # An empty list arrives as None from the command line (-p expected_nodes:=[]).
        expected = self.declare('expected_nodes', list(topics.CONTROL_NODES[1:]),
                                'nodes that must be in the graph before step 0')
        self.expected_nodes = [name for name in (expected or []) if name]
        self.latency_report = self.declare(
            'latency_report', '', 'real time: write the latency/deadline report JSON here')
        self.flow_topic = self.declare(
            'flow_control_topic', '', 'lockstep: never lead the node publishing this '
            'progress topic (the monitor) by more than max_lead_steps ("" = off)')
        self.max_lead = int(self.declare('max_lead_steps', MAX_LEAD_STEPS,
                                         'lockstep: flow-control window [steps]'))
        if self.max_lead < 1:
            raise ParameterValueError(f'{self.get_name()}: parameter max_lead_steps must be '
                                      '>= 1')
        self.clock_every = int(self.declare(
            'clock_decimation', CLOCK_DECIMATION, 'publish /clock every N steps (1: every '
            'step; the nodes compute on header stamps, /clock only feeds ROS time)'))
        if self.clock_every < 1:
            raise ParameterValueError(
                f'{self.get_name()}: parameter clock_decimation must be >= 1')
        self.codec = self.declare_choice('codec', cdr.CODEC_STRUCT, cdr.CODECS,
                                         'message (de)serialisation of the node graph')
        self.recorder_topic = self.declare(
            'recorder_progress_topic', '', 'lockstep: never lead the recorder (its latest '
            'written /clock on this topic) by more than max(max_lead_steps, 2 '
            'clock_decimation) steps ("" = off)')
        self.start_gate_file = self.declare(
            'start_gate_file', '', 'do not run step 0 before this file exists (the launcher '
            'creates it once the recorder has matched every publisher; "" = no gate)')

    def _windows(self):
        """Flow-control windows ``{reader topic: steps}`` (lockstep only)."""
        if self.mode != LOCKSTEP:
            return {}
        windows = {}
        if self.flow_topic:
            windows[self.flow_topic] = self.max_lead
        if self.recorder_topic:
            # The recorder acknowledges /clock, published every clock_every steps.
            windows[self.recorder_topic] = max(self.max_lead, 2 * self.clock_every)
        return windows

    @property
    def k(self):
        """The current step index (the state of step k is published or held)."""
        return self.stepper.k

    def _make_publishers(self):
        vec = Vector3Stamped
        self._pubs = {name: self.create_publisher(vec, name, DATA_QOS) for name in (
            topics.ATTITUDE, topics.EULER_ANGLES, topics.ANGULAR_VELOCITY,
            topics.FLIGHT_CONDITION, topics.FLIGHT_PATH, topics.OUTER_TRUTH,
            topics.INNER_TRUTH, topics.TRUE_ATTITUDE, topics.TRUE_ANGULAR_VELOCITY,
            topics.APPLIED_TORQUE)}
        self._pub_odom = self.create_publisher(Odometry, topics.ODOMETRY, DATA_QOS)
        self._pub_clock = self.create_publisher(Clock, topics.CLOCK, CLOCK_QOS)
        self._msgs = {name: conv.make_vector_msg(conv.BODY_FRAME) for name in self._pubs}
        self._msgs[topics.EULER_ANGLES].header.frame_id = conv.LAUNCH_FRAME
        # publish(name, stamp_ns, values): bytes of cdr.VectorEncoder or a filled message.
        if self.codec == cdr.CODEC_STRUCT:
            encoders = {name: cdr.VectorEncoder(msg.header.frame_id).encode
                        for name, msg in self._msgs.items()}

            def publish(name, stamp_ns, values):
                self._pubs[name].publish(encoders[name](stamp_ns, values))
        else:
            def publish(name, stamp_ns, values):
                self._pubs[name].publish(conv.fill_vector(self._msgs[name], stamp_ns, values))
        self._publish_vector = publish
        self._odom = conv.make_odometry_msg()
        self._clock = conv.make_clock_msg()

    def missing_inputs(self):
        """Expected nodes not in the graph and pipeline topics without a publisher."""
        present = set(self.get_node_names())
        nodes = [name for name in self.expected_nodes if name not in present]
        topics_missing = [name for name in PIPELINE_TOPICS if self.count_publishers(name) == 0]
        return nodes, topics_missing

    def _gate_open(self):
        return not self.start_gate_file or os.path.exists(self.start_gate_file)

    def _try_start(self):
        if self.stepper.started or self.done:
            return
        foreign = [name for name in self._pubs if self.count_publishers(name) > 1]
        if foreign:
            self.fail(f'another publisher of {", ".join(foreign)} is in ROS domain '
                      f'{os.environ.get("ROS_DOMAIN_ID", "0")}: another graph runs there; use '
                      'a ROS_DOMAIN_ID of your own', EXIT_STALLED)
            return
        nodes, missing = self.missing_inputs()
        gate = self._gate_open()
        if not nodes and not missing and gate:
            self.stepper.start()
            self._startup_timer.cancel()
            self._watchdog.kick()
            self.t_start = time.perf_counter()
            if self.mode == LOCKSTEP:
                self.publish_state()
            else:
                self._rt.start()
                self.publish_state()
                self.create_wall_timer(self.dt, self._on_tick)
        elif time.monotonic() > self._startup_deadline:
            self.fail(f'start-up timed out after {self.startup_timeout:g} s: nodes not in the '
                      f'graph: {nodes or "none"}; topics without a publisher: '
                      f'{missing or "none"}'
                      + ('' if gate else f'; start gate {self.start_gate_file} not opened '
                         '(the recorder had not matched every publisher)'), EXIT_STALLED)

    # -- the step ---------------------------------------------------------------------------
    def publish_state(self):
        """Publish /clock and the state of step k (critical-path topics first)."""
        stamp = self.k * self.dt_ns
        out = self.plant.outputs()
        measured = self.plant.measured_outputs()
        publish = self._publish_vector
        publish(topics.ATTITUDE, stamp, measured.attitude)
        publish(topics.EULER_ANGLES, stamp, measured.euler_angles)
        publish(topics.ANGULAR_VELOCITY, stamp, measured.angular_velocity)
        if self._rt is not None:
            self._rt.state_published(self.k)
        # The guidance's navigation (odometry, flight condition) is the truth
        # (docs/realism.md sec. 2).
        self._pub_odom.publish(conv.fill_odometry(
            self._odom, stamp, out.position_L, out.orientation_q_LB, out.velocity_B,
            out.angular_velocity))
        publish(topics.FLIGHT_CONDITION, stamp, flight_condition(out))
        publish(topics.FLIGHT_PATH, stamp, flight_path(out))
        publish(topics.TRUE_ATTITUDE, stamp, out.attitude)
        publish(topics.TRUE_ANGULAR_VELOCITY, stamp, out.angular_velocity)
        if self.k % self.clock_every == 0:
            self._pub_clock.publish(conv.fill_clock(self._clock, stamp))

    def _integrate(self, torque):
        """Truth terms of step k, RK4 to k+1; returns the truth pair and the torque
        applied over step k (published after)."""
        truth = self.plant.truth_lumped_terms(torque)
        self.plant.step(torque, self.dt)
        return (*truth, self.plant.applied_torque)

    def _publish_truth(self, stamp, truth):
        df_true, dd_true, applied = truth
        self._publish_vector(topics.OUTER_TRUTH, stamp, df_true)
        self._publish_vector(topics.INNER_TRUTH, stamp, dd_true)
        self._publish_vector(topics.APPLIED_TORQUE, stamp, applied)

    def _on_torque(self, msg):
        try:
            step_ns, torque = self._decode(msg)
        except cdr.CdrError as err:
            self.fail(f'{topics.TORQUE_COMMAND}: not a Vector3Stamped message: {err}',
                      EXIT_NON_FINITE)
            return
        step, remainder = divmod(step_ns, self.dt_ns)
        if remainder or not conv.all_finite(torque):
            self._reject(step_ns, torque)
            return
        if self.mode != LOCKSTEP:
            if step > self._held_step:
                self._held_torque = np.array(torque)
                self._held_step = step
                self._rt.torque_received(step)
            return
        if self.done or not self.stepper.accepts(step):
            return  # stale duplicate (or a step we are not at): lockstep ignores it
        self._watchdog.kick()
        stamp_k = self.k * self.dt_ns
        truth = self._integrate(np.array(torque))
        action = self.stepper.advance()
        if action == stepping.FINISH:
            self._publish_truth(stamp_k, truth)
            self.finish(f'flight complete: {self.steps} steps ({self.steps * self.dt:g} s) in '
                        f'{time.perf_counter() - self.t_start:.2f} s wall')
            return
        if action == stepping.PUBLISH:
            self.publish_state()
        self._publish_truth(stamp_k, truth)

    def _on_flow(self, msg):
        """The monitor's progress: stamp = the first step whose row is not complete."""
        self._on_ack(self.flow_topic, msg, 0)

    def _on_recorder(self, msg):
        """The recorder's progress: stamp = the latest /clock it has written."""
        self._on_ack(self.recorder_topic, msg, 1)

    def _on_ack(self, topic, msg, offset):
        try:
            stamp_ns = self._decode(msg)[0]
        except cdr.CdrError as err:
            self.fail(f'{topic}: not a Vector3Stamped message: {err}', EXIT_STALLED)
            return
        if topic not in self.stepper.flow.windows:
            return
        action, advanced = self.stepper.on_ack(topic, stamp_ns // self.dt_ns + offset)
        if advanced:
            self._watchdog.kick()  # the reader is alive and catching up
        if action == stepping.PUBLISH:
            self.publish_state()

    def _reject(self, step_ns, torque):
        self.rejected += 1
        message = (f'rejected {topics.TORQUE_COMMAND} stamped {step_ns} ns '
                   f'(step {step_ns / self.dt_ns:g}): {torque} is not a finite torque on '
                   f'the step grid; it was not applied to the plant')
        if self.mode == LOCKSTEP:
            self.fail(message, EXIT_NON_FINITE)
        else:
            self.get_logger().error(message + ' (holding the previous torque)')

    def _on_tick(self):
        """Real time: integrate step k with the held torque, publish step k+1."""
        if self.done:
            return
        self._rt.tick(self.k, self._held_step)
        stamp_k = self.k * self.dt_ns
        truth = self._integrate(self._held_torque)
        if self.stepper.advance() == stepping.FINISH:
            self._publish_truth(stamp_k, truth)
            self._write_latency_report()
            self.finish(f'real-time flight complete: {self.steps} steps')
            return
        self.publish_state()
        self._publish_truth(stamp_k, truth)

    # -- faults and reports -----------------------------------------------------------------
    def _check_progress(self):
        if not self.stepper.started or self.done or self.mode != LOCKSTEP:
            return
        waiting = self.stepper.waiting_for()
        limit = self.stall_limit(first_step=self.k == 0)
        if self._watchdog.idle_time() <= limit:
            return
        if waiting:
            acked = ', '.join(f'{name} at step {self.stepper.flow.acked[name]}'
                              for name in waiting)
            self.fail(f'no progress for {limit:g} s at step {self.k}: waiting for '
                      f'{acked}', EXIT_STALLED)
        else:
            nodes, missing = self.missing_inputs()
            self.fail(f'no progress for {limit:g} s at step {self.k} '
                      f'(t = {self.k * self.dt:.2f} s): no {topics.TORQUE_COMMAND} stamped '
                      f'{self.k * self.dt_ns} ns; topics without a publisher: '
                      f'{missing or "none"}; nodes gone: {nodes or "none"}', EXIT_STALLED)

    def _write_latency_report(self):
        report = self._rt.report()
        report['rejected_torques'] = self.rejected
        report['flight_wall_s'] = round(time.perf_counter() - self.t_start, 4)
        self.get_logger().info(
            'real time: state-to-torque latency median {median_ms} ms, p99 {p99_ms} ms, max '
            '{max_ms} ms; missed deadlines {missed_count}, late ticks {late_count}'.format(
                **report['latency'], missed_count=report['missed_count'],
                late_count=report['late_count']))
        if self.latency_report:
            with open(self.latency_report, 'w', encoding='utf-8') as stream:
                json.dump(report, stream, indent=2)


def main(args=None):
    node_main(PlantNode, args)


if __name__ == '__main__':
    main()
