"""Paired conversions between core values (floats, NumPy arrays) and ROS messages.

The only place where the scalar-first quaternion ``[w, x, y, z]`` of the cores meets the
message's ``x, y, z, w`` order. Writers fill a pre-allocated message in place (no per-step
allocation on the hot path); readers return plain floats. Stamps are integer nanoseconds of
the step grid (`rlv_common.core.timebase`), never floats.
"""
import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from rlv_common.core.timebase import NS_PER_S

LAUNCH_FRAME = 'launch'
BODY_FRAME = 'body'


class NonFiniteValueError(ValueError):
    """A message carried NaN or infinity; the message names the topic and the step."""


def stamp_to_ns(stamp):
    """``builtin_interfaces/Time`` -> integer nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def set_stamp(stamp, stamp_ns):
    """Write integer nanoseconds into a ``builtin_interfaces/Time`` in place."""
    stamp.sec, stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)


def time_from_ns(stamp_ns):
    """A new ``builtin_interfaces/Time`` for integer nanoseconds."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def make_vector_msg(frame_id=''):
    """A pre-allocated ``Vector3Stamped`` to be filled by `fill_vector`."""
    msg = Vector3Stamped()
    msg.header.frame_id = frame_id
    return msg


def fill_vector(msg, stamp_ns, values):
    """Fill a ``Vector3Stamped`` in place with a stamp [ns] and three floats."""
    stamp = msg.header.stamp
    stamp.sec, stamp.nanosec = divmod(stamp_ns, NS_PER_S)
    vector = msg.vector
    vector.x = float(values[0])
    vector.y = float(values[1])
    vector.z = float(values[2])
    return msg


def vector_from_msg(msg):
    """``Vector3Stamped`` -> ``(stamp_ns, (x, y, z))``."""
    stamp = msg.header.stamp
    vector = msg.vector
    return stamp.sec * NS_PER_S + stamp.nanosec, (vector.x, vector.y, vector.z)


def all_finite(values):
    """True when every float of a flat sequence is finite."""
    isfinite = math.isfinite
    for value in values:
        if not isfinite(value):
            return False
    return True


def make_clock_msg():
    """A pre-allocated ``rosgraph_msgs/Clock``."""
    return Clock()


def fill_clock(msg, stamp_ns):
    """Fill a ``Clock`` message in place."""
    msg.clock.sec, msg.clock.nanosec = divmod(stamp_ns, NS_PER_S)
    return msg


def make_odometry_msg():
    """A pre-allocated ``nav_msgs/Odometry`` in the launch frame with body-frame twist."""
    msg = Odometry()
    msg.header.frame_id = LAUNCH_FRAME
    msg.child_frame_id = BODY_FRAME
    return msg


def fill_odometry(msg, stamp_ns, position_L, q_LB, velocity_B, omega_B):
    """Fill an ``Odometry`` in place (REP 105: pose in header frame, twist in child frame).

    Parameters
    ----------
    position_L : sequence of 3 floats
        Position in the launch frame L [m].
    q_LB : sequence of 4 floats
        Scalar-first quaternion ``[w, x, y, z]`` rotating body vectors into L.
    velocity_B, omega_B : sequence of 3 floats
        Body-frame velocity [m/s] and body rates [rad/s].
    """
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS_PER_S)
    pose = msg.pose.pose
    pose.position.x = float(position_L[0])
    pose.position.y = float(position_L[1])
    pose.position.z = float(position_L[2])
    pose.orientation.w = float(q_LB[0])
    pose.orientation.x = float(q_LB[1])
    pose.orientation.y = float(q_LB[2])
    pose.orientation.z = float(q_LB[3])
    twist = msg.twist.twist
    twist.linear.x = float(velocity_B[0])
    twist.linear.y = float(velocity_B[1])
    twist.linear.z = float(velocity_B[2])
    twist.angular.x = float(omega_B[0])
    twist.angular.y = float(omega_B[1])
    twist.angular.z = float(omega_B[2])
    return msg


def odometry_from_msg(msg):
    """``Odometry`` -> ``(stamp_ns, position_L, q_LB [w, x, y, z], velocity_B, omega_B)``."""
    stamp = msg.header.stamp
    pose = msg.pose.pose
    position, orientation = pose.position, pose.orientation
    twist = msg.twist.twist
    linear, angular = twist.linear, twist.angular
    return (stamp.sec * NS_PER_S + stamp.nanosec,
            (position.x, position.y, position.z),
            (orientation.w, orientation.x, orientation.y, orientation.z),
            (linear.x, linear.y, linear.z),
            (angular.x, angular.y, angular.z))


def odometry_values(decoded):
    """Flat tuple of the 16 floats of an `odometry_from_msg` result (for finiteness checks)."""
    _, position, quaternion, velocity, omega = decoded
    return position + quaternion + velocity + omega
