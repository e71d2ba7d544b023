"""Explicit QoS profiles of the node graph.

Data topics: reliable, keep-last `DATA_DEPTH`, transient-local. Reliable means that lockstep
never drops a message: a sample lost at the transport (DDS drops samples at the shared-memory
transport when a reader's process is descheduled on a loaded machine, docs/recording.md
"No lost data") is repaired from the writer's history, but only while the history still
holds it. The reader learns about a gap from the writer's heartbeat, which can come seconds
later: at 500 steps/s, depth 100 lost samples in about half of E's synthetic runs, depth 2000
in none (docs/recording.md). Hence 2000 steps (4 s at 500 steps/s), also 4x the flow-control
window `MAX_LEAD_STEPS`, so a subscriber that is up to the window behind can still be served.
Transient-local closes the start-up race: a message published before a late subscription has
matched is delivered to it on matching (up to the depth) instead of being lost, so no step-0
value depends on discovery timing. Every subscription QoS (volatile or transient-local)
matches these publishers.

``/clock``: reliable, keep-last `DATA_DEPTH`, transient-local, so that a recording holds every
/clock published: a sample dropped at the transport is repaired from the history, and one
published before the recorder's reader matched the plant's writer is delivered on matching.
A reliable transient-local writer also serves volatile best-effort readers: rclpy's
TimeSource subscribes best effort, depth 1, as rclcpp's ``ClockQoS``.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Subscriptions of nodes off the critical path that may lag the lockstep graph (the monitor):
# the plant never leads the monitor by more than MAX_LEAD_STEPS steps (flow control on
# /rlv/monitor/progress), so a reader queue of 4x that never overflows.
MAX_LEAD_STEPS = 500
DATA_DEPTH = 4 * MAX_LEAD_STEPS

DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DATA_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

LAGGING_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=4 * MAX_LEAD_STEPS,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DATA_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
