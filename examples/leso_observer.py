#!/usr/bin/env python3
"""Linear extended state observer (LESO) node: a replacement observer for either loop.

Written against ``docs/node-contract.md`` only (rclpy, geometry_msgs, numpy; nothing of this
repository), so it shows what any replacement observer must do. Run it in the graph with::

    scripts/run_sim.sh --replace outer_observer='python examples/leso_observer.py' \\
                       --replace inner_observer='python examples/leso_observer.py'

Observer (Han's LESO with Gao's bandwidth parameterisation, Gao 2003), per axis on the
control-oriented model of eq. (3), ``dz/dt = model_rate + D``:

    E = z_hat - z
    z_hat' = model_rate + d_hat - beta_1 E,   d_hat' = -beta_2 E
    beta_1 = 2 omega_o,  beta_2 = omega_o^2   (both observer poles at s = -omega_o)

outer loop: ``z = wrap(Omega - Omega_d)``, ``model_rate = R omega - dOmega_d/dt``, D = Delta f;
inner loop: ``z = omega - omega_c``, ``model_rate = J0^-1 Phi J0 omega + J0^-1 M -
d omega_c/dt``, D = Delta d. One forward-Euler step per dt (discrete poles at 1 - omega_o dt).

Parameters (from the run's parameter file; every other key is accepted and ignored):
``leso.bandwidth`` omega_o [rad/s] (default 12.7: the natural frequency sqrt(162) of the
paper-gain SESO linearised at E = 0, so both observers have the same small-signal integral
gain), ``loop`` (default from the node name), ``inertia`` (inner loop, J0 diagonal [kg m^2]),
and the graph's ``dt``, ``duration``, ``mode``, ``stall_timeout``.
Exit: 0 after the last step, 2 bad parameter, 3 inputs stalled, 4 bad input, 130 interrupted.
"""
import math
import sys
import time

from geometry_msgs.msg import Vector3Stamped
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

DEFAULT_BANDWIDTH = 12.7  # rad/s, see the module docstring
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                 reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
INPUTS = {'outer': ('/rlv/state/attitude', '/rlv/state/angular_velocity',
                    '/rlv/state/euler_angles', '/rlv/guidance/attitude_command',
                    '/rlv/guidance/attitude_command_rate'),
          'inner': ('/rlv/state/angular_velocity', '/rlv/control/rate_command',
                    '/rlv/control/rate_command_rate', '/rlv/control/torque_command')}
TRIGGER = {'outer': (0, 1, 2), 'inner': (1, 2, 3)}  # real time: slots of one step
OUTPUT = {'outer': '/rlv/observer/outer/estimate', 'inner': '/rlv/observer/inner/estimate'}


class LinearESO:
    """Three decoupled second-order LESOs, ``beta_1 = 2 omega_o``, ``beta_2 = omega_o^2``."""

    def __init__(self, bandwidth):
        self.beta_1, self.beta_2 = 2.0 * bandwidth, bandwidth ** 2
        self.z_hat, self.d_hat = None, np.zeros(3)

    def update(self, z, model_rate, dt):
        """One forward-Euler step k -> k+1; returns the disturbance estimate of step k+1."""
        if self.z_hat is None:
            self.z_hat = np.array(z, dtype=float)  # start without an artificial error
        error = self.z_hat - z
        self.z_hat = self.z_hat + dt * (model_rate + self.d_hat - self.beta_1 * error)
        self.d_hat = self.d_hat - dt * self.beta_2 * error
        return self.d_hat


def complete(values):
    return all(value is not None for value in values)


def wrap(angle):
    return np.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


def outer_signals(attitude, angular_velocity, euler_angles, command, command_rate):
    """(z, model_rate) of the outer loop; R of eq. (3) with psi = euler_angles[1]."""
    alpha, beta, gamma = attitude
    tan_b, tan_psi = math.tan(beta), math.tan(euler_angles[1])
    r_matrix = np.array([[-tan_b * math.cos(alpha), tan_b * math.sin(alpha), 1.0],
                         [math.sin(alpha), math.cos(alpha), 0.0],
                         [1.0, tan_psi * math.sin(gamma), tan_psi * math.cos(gamma)]])
    return wrap(attitude - command), r_matrix @ angular_velocity - command_rate


def inner_signals(angular_velocity, rate_command, rate_command_rate, torque, inertia):
    """(z, model_rate) of the inner loop; ``Phi v = v x omega``, so J0^-1 Phi J0 omega."""
    gyroscopic = np.cross(inertia * angular_velocity, angular_velocity) / inertia
    return (angular_velocity - rate_command,
            gyroscopic + torque / inertia - rate_command_rate)


class LESONode(Node):
    def __init__(self):
        super().__init__('outer_observer', allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=True)
        self.loop = self.param('loop', 'inner' if self.get_name().startswith('inner')
                               else 'outer')
        self.dt = float(self.param('dt', 0.01))
        self.dt_ns = round(self.dt * 1e9)
        self.mode = self.param('mode', 'lockstep')
        self.steps = round(float(self.param('duration', 500.0)) / self.dt)
        self.stall_timeout = float(self.param('stall_timeout', 10.0))
        bandwidth = float(self.param('leso.bandwidth', DEFAULT_BANDWIDTH))
        if self.loop not in INPUTS or self.mode not in ('lockstep', 'realtime') \
                or not 0.0 < bandwidth * self.dt < 2.0:  # forward Euler needs omega_o dt < 2
            raise ValueError(f'loop={self.loop!r}, mode={self.mode!r}, leso.bandwidth='
                             f'{bandwidth!r} with dt={self.dt!r}: not a valid configuration')
        if self.loop == 'inner':
            self.inertia = np.array(self.param('inertia', [0.0, 0.0, 0.0]), dtype=float)
            if self.inertia.shape != (3,) or not np.all(self.inertia > 0.0):
                raise ValueError(f'parameter inertia must be 3 values > 0, got {self.inertia}')
        self.eso = LinearESO(bandwidth)
        self.inputs = INPUTS[self.loop]
        self.pending, self.next_step = {}, 0  # lockstep: {step: [value per slot]}
        self.latest, self.latest_step = [None] * len(self.inputs), [-1] * len(self.inputs)
        self.started, self.last_progress = False, time.monotonic()
        self.done = Future()
        self.msg = Vector3Stamped()
        self.msg.header.frame_id = 'body'
        self.pub = self.create_publisher(Vector3Stamped, OUTPUT[self.loop], QOS)
        for slot, topic in enumerate(self.inputs):
            self.create_subscription(Vector3Stamped, topic,
                                     lambda msg, slot=slot: self.on_input(slot, msg), QOS)
        # Watchdogs on the steady clock: the ROS clock (use_sim_time) moves only with /clock.
        self.create_timer(0.25, self.check_stall, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def param(self, name, default):
        return self.get_parameter_or(name, Parameter(name, value=default)).value

    def publish(self, step, values):
        self.msg.header.stamp.sec, self.msg.header.stamp.nanosec = divmod(
            step * self.dt_ns, 1_000_000_000)
        self.msg.vector.x, self.msg.vector.y, self.msg.vector.z = (float(v) for v in values)
        self.pub.publish(self.msg)

    def on_input(self, slot, msg):
        stamp = msg.header.stamp
        step, off_grid = divmod(stamp.sec * 1_000_000_000 + stamp.nanosec, self.dt_ns)
        value = np.array((msg.vector.x, msg.vector.y, msg.vector.z))
        if off_grid or not np.all(np.isfinite(value)):
            if self.mode == 'lockstep':
                self.end(4, f'{self.inputs[slot]} step {step}: {value} not finite or off grid')
            return  # real time: hold the last good value
        if not self.started:  # the estimate of the first step exists before any update
            self.started, self.last_progress = True, time.monotonic()  # stall clock starts
            self.publish(step, self.eso.d_hat)
        if self.mode == 'lockstep':
            if step >= self.next_step and self.pending.setdefault(
                    step, [None] * len(self.inputs))[slot] is None:
                self.pending[step][slot] = value
            while complete(self.pending.get(self.next_step, [None])):
                self.run_step(self.next_step, self.pending.pop(self.next_step))
        elif step >= self.latest_step[slot]:
            self.latest[slot], self.latest_step[slot] = value, step
            if all(self.latest_step[i] == step for i in TRIGGER[self.loop]) \
                    and step >= self.next_step and complete(self.latest):
                self.run_step(step, list(self.latest))

    def run_step(self, step, values):
        """Inputs of step k complete: update and publish the estimate stamped k + 1."""
        if self.done.done():
            return
        if self.loop == 'outer':
            z, model_rate = outer_signals(*values)
        else:
            z, model_rate = inner_signals(*values, self.inertia)
        self.publish(step + 1, self.eso.update(z, model_rate, self.dt))
        self.next_step, self.last_progress = step + 1, time.monotonic()
        if step >= self.steps - 1:
            self.end(0, f'last step {step} done')

    def check_stall(self):
        if self.started and time.monotonic() - self.last_progress > self.stall_timeout:
            self.end(3, f'no complete input set for {self.stall_timeout:g} s at step '
                     f'{self.next_step}')

    def end(self, code, message):
        if not self.done.done():
            (self.get_logger().info if code == 0 else self.get_logger().error)(message)
            self.done.set_result(code)


def main():
    rclpy.init(args=sys.argv)
    try:
        node = LESONode()
    except ValueError as err:
        print(f'leso_observer: ERROR: invalid parameter: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    code, executor = 0, EventsExecutor()  # callbacks dispatched in C++: ~2x faster
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.done.done():
            executor.spin_until_future_complete(node.done, timeout_sec=0.5)
        code = node.done.result() if node.done.done() else 0
        if code == 0:  # the last estimates must reach every subscriber before we exit
            node.pub.wait_for_all_acked(Duration(seconds=8.0))
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == '__main__':
    main()
