"""The stack's own interfaces travel between two nodes over DDS, in-process."""

import math
import os

from builtin_interfaces.msg import Time
from pendulum_msgs.msg import JointCommand
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy


def test_discovery_is_isolated_to_this_run():
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 100


@pytest.mark.parametrize('effort', [[0.0], [1.5, -2.25], [math.pi] * 4])
def test_joint_command_round_trip(ros_env, effort):
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    talker = ros_env.node('talker')
    listener = ros_env.node('listener')
    received = []
    listener.create_subscription(JointCommand, 'joint_commands', received.append, qos)
    pub = talker.create_publisher(JointCommand, 'joint_commands', qos)
    ros_env.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'discovery')

    msg = JointCommand()
    msg.header.stamp = talker.get_clock().now().to_msg()
    msg.header.frame_id = 'base_link'
    msg.state_stamp = Time(sec=12, nanosec=345_000_000)
    msg.effort = effort
    pub.publish(msg)
    ros_env.spin_until(lambda: received, 30.0, 'the JointCommand')

    got = received[0]
    assert list(got.effort) == effort
    assert (got.state_stamp.sec, got.state_stamp.nanosec) == (12, 345_000_000)
    assert got.header.frame_id == 'base_link'
    assert got.header.stamp == msg.header.stamp


def test_every_interface_imports():
    from pendulum_msgs.action import GolfSwing, StateTransfer
    from pendulum_msgs.msg import (
        DoubleTransferStatus,
        GolfImpact,
        GolfStatus,
        PlantStatus,
        SphericalBalanceStatus,
    )
    from pendulum_msgs.srv import Calibrate, Reset

    impact = GolfImpact()
    assert len(impact.pre_state) == 4 and len(impact.post_state) == 4
    for cls in (GolfStatus, DoubleTransferStatus, SphericalBalanceStatus, PlantStatus,
                Reset.Request, Calibrate.Response, GolfSwing.Goal, GolfSwing.Feedback,
                StateTransfer.Result):
        assert cls() is not None
    assert len(SphericalBalanceStatus().effort) == 2


def test_experiment_status_messages_round_trip(ros_env):
    """Each experiment's status keeps its named fields (units in the .msg files) over DDS."""
    from pendulum_common.qos import STATE_QOS, STATUS_PUBLISHER_QOS
    from pendulum_msgs.msg import DoubleTransferStatus, GolfStatus, SphericalBalanceStatus

    sent = [
        GolfStatus(phase='approach', armed=True, energy=1.25, energy_reference=1.5, rho1=-0.1,
                   rho2=0.2, rho3=-0.3, sigma=0.4, head_speed=12.5, effort=-3.0),
        DoubleTransferStatus(phase='stabilize_UU', target='UU', equilibrium='UU',
                             path='DD-UD-UU', leg=1, armed=True, link1_energy=1.35,
                             link1_energy_ud=1.353, link2_energy=0.42, theta1_reference=0.01,
                             hold_time=4.5, effort=12.0),
        SphericalBalanceStatus(phase='balancing', armed=True, x3=0.01, x4=-0.02, x3_rate=0.1,
                               x4_rate=-0.2, tip_delay=0.015, tips_applied=7, energy=0.3,
                               energy_reference=0.31, tip_speed=0.05, effort=[0.5, -0.25]),
    ]
    talker, listener = ros_env.node('status_talker'), ros_env.node('status_listener')
    for i, msg in enumerate(sent):
        received = []
        topic = f'status_{i}'
        listener.create_subscription(type(msg), topic, received.append, STATE_QOS)
        pub = talker.create_publisher(type(msg), topic, STATUS_PUBLISHER_QOS)
        ros_env.spin_until(lambda p=pub: p.get_subscription_count() > 0, 30.0, 'discovery')
        msg.header.stamp = Time(sec=3, nanosec=1500)
        pub.publish(msg)
        ros_env.spin_until(lambda r=received: r, 30.0, type(msg).__name__)
        got = received[0]
        for field in msg.get_fields_and_field_types():
            a, b = getattr(got, field), getattr(msg, field)
            if field == 'effort' and not isinstance(b, float):  # a fixed array: numpy
                a, b = list(a), list(b)
            assert a == b, field
