"""The baseline process of benchmark 4 (started by bench/bench_recording.py).

``python bench/bench_nodes.py count --out FILE.npz``: a plain rclpy subscriber counting
``/bench/rec`` (SingleThreadedExecutor.spin) until SIGINT, then saving the count and the first
and last receive times.
"""

import argparse
import sys
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


def run_count(node):
    topic = '/bench/rec'
    n = {'count': 0, 'first': 0, 'last': 0}

    def cb(m):
        n['count'] += 1
        n['last'] = time.time_ns()
        if n['count'] == 1:
            n['first'] = n['last']
    node.create_subscription(JointState, topic, cb, QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return {k: np.array(v) for k, v in n.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('role', choices=('count',))
    ap.add_argument('--out', required=True)
    args = ap.parse_args()
    rclpy.init()  # SIGINT shuts the context down: spin ends, the results are saved
    node = rclpy.create_node(f'bench_{args.role}')
    np.savez(args.out, **run_count(node))
    print(f'{args.role}: saved {args.out}', file=sys.stderr)


if __name__ == '__main__':
    main()
