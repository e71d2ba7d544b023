#!/usr/bin/env python3
"""Start-up cost of an observer node: process start -> in the graph -> matched -> first value.

Usage::

    python examples/measure_startup.py --params RUN_DIR/params.yaml --repeat 5 \\
        --node outer_observer -- python examples/leso_observer.py

Starts the command with the ROS arguments the launcher appends (``--ros-args --params-file
FILE -r __node:=NODE``), as the graph would, and measures on wall time from ``Popen``:
``in_graph_s`` (the node name is discovered), ``matched_s`` (its estimate publisher matched
this probe's subscription), ``first_value_s`` (its first estimate received; the probe
publishes the state of step 0 once matched, which is the first input of an observer).
Prints one JSON object: every repetition and the medians. Use it in a ROS domain of its own
(``ROS_DOMAIN_ID``; loopback only).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

from geometry_msgs.msg import Vector3Stamped
import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                 reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
STATE = ('/rlv/state/attitude', '/rlv/state/angular_velocity', '/rlv/state/euler_angles')


def measure_once(probe, command, node_name, params, timeout):
    loop = 'inner' if node_name.startswith('inner') else 'outer'
    received = []
    sub = probe.create_subscription(Vector3Stamped, f'/rlv/observer/{loop}/estimate',
                                    received.append, QOS)
    pubs = [probe.create_publisher(Vector3Stamped, topic, QOS) for topic in STATE]
    argv = command + ['--ros-args', '--params-file', params, '-r', f'__node:={node_name}']
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    times = {}
    try:
        while 'first_value_s' not in times:
            rclpy.spin_once(probe, timeout_sec=0.005)
            now = time.perf_counter() - start
            if now > timeout or proc.poll() is not None:
                raise RuntimeError(f'{argv}: no estimate after {now:.1f} s '
                                   f'(exit {proc.poll()}; reached {sorted(times)})')
            if 'in_graph_s' not in times and node_name in probe.get_node_names():
                times['in_graph_s'] = now
            if 'matched_s' not in times and sub.get_publisher_count() > 0:
                times['matched_s'] = now
                msg = Vector3Stamped()  # state of step 0: stamp 0, zeros
                for pub in pubs:
                    pub.publish(msg)
            if received:
                times['first_value_s'] = now
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        probe.destroy_subscription(sub)
        for pub in pubs:
            probe.destroy_publisher(pub)
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--params', required=True, help='a run\'s params.yaml')
    parser.add_argument('--node', default='outer_observer')
    parser.add_argument('--repeat', type=int, default=5)
    parser.add_argument('--timeout', type=float, default=60.0)
    parser.add_argument('command', nargs='+', help='the node command (after --)')
    args = parser.parse_args()
    rclpy.init()
    probe = rclpy.create_node('startup_probe')
    runs = []
    try:
        for _ in range(args.repeat):
            runs.append(measure_once(probe, args.command, args.node,
                                     os.path.abspath(args.params), args.timeout))
            time.sleep(1.0)  # let the previous node leave the graph
    finally:
        probe.destroy_node()
        rclpy.try_shutdown()
    medians = {key: round(statistics.median(run[key] for run in runs), 3) for key in runs[0]}
    print(json.dumps({'command': args.command, 'node': args.node, 'median': medians,
                      'runs': runs}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
