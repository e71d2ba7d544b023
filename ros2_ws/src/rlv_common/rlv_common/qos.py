"""Explicit QoS profiles of the node graph.

Data topics: reliable, keep-last 100, transient-local. Reliable + a deep queue means that
lockstep never drops a message (a node is at most a few steps behind its inputs, because the
plant waits for the torque of every step). Transient-local closes the start-up race: a message
published before a late subscription has matched is delivered to it on matching (up to the
queue depth) instead of being lost, so no step-0 value depends on discovery timing. Every
subscription QoS (volatile or transient-local) matches these publishers.

``/clock``: keep-last 1, best effort, volatile, as rclcpp's ``ClockQoS`` (the subscription of
rclpy's TimeSource is best effort, depth 1).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DATA_DEPTH = 100

DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DATA_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# Subscriptions of nodes off the critical path that may lag the lockstep graph (the monitor):
# a deep reader queue; the plant never leads the monitor by more than MAX_LEAD_STEPS steps
# (flow control on /rlv/monitor/progress), so this queue never overflows.
MAX_LEAD_STEPS = 500
LAGGING_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=4 * MAX_LEAD_STEPS,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
