"""The naive pair of bench/realtime_recorded.py: the loop as plain rclpy would write it.

``python bench/naive_pair.py talker|echo [--period 0.0015] [--prefix /naive]``; each runs
until SIGINT.

* ``talker``: an ordinary ``create_timer(period)`` publishing ``sensor_msgs/JointState``
  stamped with the node's clock on ``<prefix>/joint_states`` (the plant's role), and
  subscribed to ``<prefix>/joint_commands``.
* ``echo``: answers every state with a ``pendulum_msgs/JointCommand`` whose ``state_stamp``
  is the state's stamp, on ``<prefix>/joint_commands`` (the controller's role).

Both are spun the ordinary way (``rclpy.spin``: a SingleThreadedExecutor), with the stack's
QoS (``pendulum_common.qos``) and nothing else: no private wait sets, no real-time priority.
"""

from __future__ import annotations

import argparse

from pendulum_common.qos import (
    COMMAND_PUBLISHER_QOS,
    COMMAND_QOS,
    STATE_QOS,
    STREAM_PUBLISHER_QOS,
)
from pendulum_msgs.msg import JointCommand
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState


def talker(node: Node, period: float, prefix: str) -> None:
    pub = node.create_publisher(JointState, f'{prefix}/joint_states', STREAM_PUBLISHER_QOS)
    node.create_subscription(JointCommand, f'{prefix}/joint_commands', lambda _m: None,
                             COMMAND_QOS)
    clock = node.get_clock()

    def tick() -> None:
        msg = JointState()
        msg.header.stamp = clock.now().to_msg()
        msg.name = ['arm_joint', 'pendulum_joint']
        msg.position = [0.0, 3.14]
        msg.velocity = [0.0, 0.0]
        msg.effort = [0.0, 0.0]
        pub.publish(msg)

    node.create_timer(period, tick)


def echo(node: Node, period: float, prefix: str) -> None:
    pub = node.create_publisher(JointCommand, f'{prefix}/joint_commands', COMMAND_PUBLISHER_QOS)

    def answer(state: JointState) -> None:
        cmd = JointCommand()
        cmd.header.stamp = node.get_clock().now().to_msg()
        cmd.state_stamp = state.header.stamp
        cmd.effort = [0.0]
        pub.publish(cmd)

    node.create_subscription(JointState, f'{prefix}/joint_states', answer, STATE_QOS)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('role', choices=('talker', 'echo'))
    ap.add_argument('--period', type=float, default=0.0015)
    ap.add_argument('--prefix', default='/naive')
    args = ap.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node(f'naive_{args.role}')
    {'talker': talker, 'echo': echo}[args.role](node, args.period, args.prefix)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
