"""A stand-in for the node graph's output: every contract topic at a lockstep-like pace.

``python -m rlv_recorder.synthetic_publisher --steps N [--steps-per-second R] [--counts F]``

Per step k (stamp k*dt) it publishes /clock, nav_msgs/Odometry on /rlv/state/odometry and a
Vector3Stamped on every other ``/rlv/...`` contract topic, with the graph's QoS
(`rlv_common.qos`) and values that are a known function of (topic index, k), so that tests
can check every recorded value (`expected_vector`). It waits for ``--wait-subscribers``
matched subscriptions on every topic before step 0, and writes the per-topic published counts
to ``--counts`` as JSON. Used by the recorder tests and the benchmark (scripts/
benchmark_recorder.sh), never by the flight software.
"""
import argparse
import json
import sys
import time

from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rlv_common import qos, topics
from rosgraph_msgs.msg import Clock

DT_NS = 10_000_000


def expected_vector(topic_index, step):
    """The (x, y, z) published on the topic_index-th vector topic at step k (floats)."""
    return (topic_index + step * 1e-3, -0.5 * step, float(step % 7) - 1.25e-7 * topic_index)


def vector_topics():
    return [t.name for t in topics.TOPICS
            if t.type == topics.VECTOR and t.name.startswith('/rlv/')]


class SyntheticGraph(Node):
    """Publishers of the contract topics (see module docstring)."""

    def __init__(self, name='rlv_synthetic_graph', data_depth=None, reliable_clock=False):
        super().__init__(name)
        data_qos = qos.DATA_QOS if data_depth is None else QoSProfile(
            history=qos.DATA_QOS.history, depth=data_depth,
            reliability=qos.DATA_QOS.reliability, durability=qos.DATA_QOS.durability)
        clock_qos = qos.CLOCK_QOS if not reliable_clock else QoSProfile(
            history=qos.CLOCK_QOS.history, depth=max(data_depth or 0, 100),
            reliability=ReliabilityPolicy.RELIABLE, durability=qos.CLOCK_QOS.durability)
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, clock_qos)
        self.odom_pub = self.create_publisher(Odometry, topics.ODOMETRY, data_qos)
        self.vector_pubs = [(name, self.create_publisher(Vector3Stamped, name, data_qos))
                            for name in vector_topics()]
        self.counts = {topics.CLOCK: 0, topics.ODOMETRY: 0}
        self.counts.update({name: 0 for name, _ in self.vector_pubs})

    def publish_step(self, step):
        sec, nanosec = divmod(step * DT_NS, 1_000_000_000)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = sec, nanosec
        self.clock_pub.publish(clock)
        self.counts['/clock'] += 1
        for index, (name, pub) in enumerate(self.vector_pubs):
            msg = Vector3Stamped()
            msg.header.stamp = clock.clock
            msg.vector.x, msg.vector.y, msg.vector.z = expected_vector(index, step)
            pub.publish(msg)
            self.counts[name] += 1
        odom = Odometry()
        odom.header.stamp = clock.clock
        odom.header.frame_id = 'launch'
        odom.child_frame_id = 'body'
        odom.pose.pose.position.x = float(step)
        odom.pose.pose.orientation.w = 1.0
        odom.twist.twist.linear.x = 5941.0 - step * 1e-2
        self.odom_pub.publish(odom)
        self.counts['/rlv/state/odometry'] += 1


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m rlv_recorder.synthetic_publisher')
    parser.add_argument('--steps', type=int, required=True)
    parser.add_argument('--steps-per-second', type=float, default=100.0,
                        help='wall-clock pace (0: as fast as possible)')
    parser.add_argument('--counts', help='write the published counts here (JSON)')
    parser.add_argument('--wait-subscribers', type=int, default=0,
                        help='wait until every topic has this many matched subscriptions')
    parser.add_argument('--wait-timeout', type=float, default=20.0)
    parser.add_argument('--data-depth', type=int,
                        help='history depth of the data topics (default: rlv_common.qos)')
    parser.add_argument('--reliable-clock', action='store_true',
                        help='publish /clock reliable (default: rlv_common.qos.CLOCK_QOS)')
    parser.add_argument('--linger', type=float, default=0.0,
                        help='keep publishers alive S seconds after the last step')
    parser.add_argument('--ack-timeout', type=float, default=60.0, metavar='S',
                        help='after the last step, wait up to S s until every reliable '
                        'subscriber acknowledged every sample')
    args = parser.parse_args(argv)
    rclpy.init()
    node = SyntheticGraph(data_depth=args.data_depth, reliable_clock=args.reliable_clock)
    try:
        deadline = time.monotonic() + args.wait_timeout
        pubs = [node.clock_pub, node.odom_pub] + [pub for _, pub in node.vector_pubs]
        while min(p.get_subscription_count() for p in pubs) < args.wait_subscribers:
            if time.monotonic() > deadline:
                short = [p.topic_name for p in pubs
                         if p.get_subscription_count() < args.wait_subscribers]
                print(f'synthetic_publisher: too few subscribers on {short}', file=sys.stderr)
                return 1
            rclpy.spin_once(node, timeout_sec=0.05)
        start = time.monotonic()
        for step in range(args.steps):
            if args.steps_per_second > 0:
                delay = start + step / args.steps_per_second - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            node.publish_step(step)
        elapsed = time.monotonic() - start
        print(f'synthetic_publisher: {args.steps} steps in {elapsed:.2f} s', flush=True)
        # Exit only once the subscribers hold every sample: a test may stop them right after.
        for pub in pubs:
            if not pub.wait_for_all_acked(Duration(seconds=args.ack_timeout)):
                print(f'synthetic_publisher: {pub.topic_name} not acknowledged within '
                      f'{args.ack_timeout} s', file=sys.stderr)
                return 1
        if args.counts:
            with open(args.counts, 'w', encoding='utf-8') as handle:
                json.dump(node.counts, handle, indent=1)
        time.sleep(args.linger)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
