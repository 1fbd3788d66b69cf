"""In-process test of the vision node: image in, tip position out."""

import time

import numpy as np
from numpy.testing import assert_allclose
from pendulum_sim.core.camera import PinholeCamera
from pendulum_vision.core.calibration import fit_affine, grid_points
import pytest

rclpy = pytest.importorskip('rclpy')


def test_image_to_tip(tmp_path, private_ros_domain):
    from geometry_msgs.msg import PointStamped
    from pendulum_vision.vision_node import VisionNode
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    cam = PinholeCamera()
    xy = grid_points()
    uv = cam.project(np.column_stack([xy, np.zeros(len(xy))]))
    path = tmp_path / 'cal.yaml'
    fit_affine(uv[:, 0], uv[:, 1], xy[:, 0], xy[:, 1]).to_yaml(path)

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_ros_domain)
    try:
        node = VisionNode(context=context, parameter_overrides=[
            Parameter('calibration_file', value=str(path))])
        peer = rclpy.create_node('peer', context=context)
        tips, cals = [], []
        peer.create_subscription(PointStamped, '/vision/tip', tips.append, 10)
        peer.create_subscription(String, '/vision/calibration', cals.append,
                                 QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        pub = peer.create_publisher(Image, '/camera/image_raw', qos_profile_sensor_data)
        ex = rclpy.executors.SingleThreadedExecutor(context=context)
        ex.add_node(node)
        ex.add_node(peer)
        img = cam.render((0.05, -0.03, 0.0), np.random.default_rng(0))
        msg = Image(height=480, width=640, encoding='mono8', step=640, data=img.tobytes())
        msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
        # The latched calibration reaches the peer once discovery has matched the two; wait for
        # it as for the tip, not for the tip alone.
        deadline = time.monotonic() + 30.0
        while not (tips and cals) and time.monotonic() < deadline:
            if not tips:
                pub.publish(msg)
            ex.spin_once(timeout_sec=0.05)
        assert tips, 'no tip published'
        t = tips[0]
        assert t.header.frame_id == 'workspace'
        assert (t.header.stamp.sec, t.header.stamp.nanosec) == (12, 345)
        assert_allclose((t.point.x, t.point.y), (0.05, -0.03), atol=2e-4)
        assert cals and 'model: affine' in cals[0].data
        # A degenerate fit keeps the active calibration.
        cal, message = node.calibrate([1, 2, 3], [1, 2, 3], [0, 1, 2], [0, 1, 2])
        assert cal is None and 'collinear' in message and node.store.active is not None
        res = node.set_parameters([Parameter('threshold', value=300)])
        assert not res[0].successful
        # The marker is tracked in a region around the last detection, whole-frame results.
        assert node.get_parameter('roi_margin').value == 32.0
        assert not node.set_parameters([Parameter('roi_margin', value=-1.0)])[0].successful
        assert node.set_parameters([Parameter('roi_margin', value=20.0)])[0].successful
        assert node._tracker.margin == 20.0 and node._tracker.last is None
        moved = cam.render((0.052, -0.031, 0.0), np.random.default_rng(1))
        first, _ = node.process(img)
        second, xy = node.process(moved)
        assert first.found and second.found and node._tracker.region_frames == 1
        assert_allclose(xy, (0.052, -0.031), atol=2e-4)
    finally:
        rclpy.shutdown(context=context)
