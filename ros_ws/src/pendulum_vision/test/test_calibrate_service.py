"""The /vision/calibrate service: fit, persist, latch, and refuse bad input keeping the old fit."""

import math
import time

import numpy as np
from pendulum_sim.core.camera import PinholeCamera
from pendulum_vision.core.calibration import grid_points
import pytest

rclpy = pytest.importorskip('rclpy')


def _call(ex, client, **fields):
    from pendulum_msgs.srv import Calibrate
    future = client.call_async(Calibrate.Request(**fields))
    ex.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done()
    return future.result()


def test_calibrate_service(tmp_path, private_ros_domain):
    from pendulum_msgs.srv import Calibrate
    from pendulum_vision.vision_node import VisionNode
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    path = tmp_path / 'cal.yaml'
    cam = PinholeCamera(position=[0.35, 0.30, 1.5])
    xy = grid_points(5, (0.25, 0.45, 0.2, 0.4))
    uv = cam.project(np.column_stack([xy, np.full(len(xy), 0.5)]))
    rng = np.random.default_rng(1)
    uv_noisy = uv + rng.normal(0, 0.05, uv.shape)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_ros_domain)
    try:
        node = VisionNode(context=context, parameter_overrides=[
            Parameter('calibration_file', value=str(path))])
        peer = rclpy.create_node('peer', context=context)
        cals = []
        peer.create_subscription(String, '/vision/calibration', cals.append,
                                 QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        client = peer.create_client(Calibrate, '/vision/calibrate')
        ex = rclpy.executors.SingleThreadedExecutor(context=context)
        ex.add_node(node)
        ex.add_node(peer)
        assert client.wait_for_service(timeout_sec=10.0)

        res = _call(ex, client, u=list(uv_noisy[:, 0]), v=list(uv_noisy[:, 1]),
                    x=list(xy[:, 0]), y=list(xy[:, 1]), model='affine')
        assert res.success, res.message
        assert res.points == 25 and len(res.coefficients) == 6
        assert 0.0 < res.rms < 1e-4 and res.rms <= res.max_error < 3e-4
        assert path.exists()
        # The fitted map: the camera looks straight down, so eq. (4) is exact up to the noise.
        assert node.store.active.to_workspace(*uv[12]) == pytest.approx(xy[12], abs=2e-4)
        deadline = time.monotonic() + 30.0  # the latched calibration waits for discovery
        while not cals and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        assert cals and 'affine' in cals[-1].data
        good = node.store.active

        bad_inputs = {
            'collinear': dict(u=[1.0, 2.0, 3.0], v=[1.0, 2.0, 3.0], x=[0.0, 1.0, 2.0],
                              y=[0.0, 1.0, 2.0]),
            'too few': dict(u=[1.0, 2.0], v=[1.0, 5.0], x=[0.0, 1.0], y=[0.0, 1.0]),
            'mismatched': dict(u=[1.0, 2.0, 3.0], v=[1.0, 5.0], x=[0.0, 1.0, 2.0],
                               y=[0.0, 1.0, 3.0]),
            'non-finite': dict(u=[1.0, 2.0, math.nan, 4.0], v=[1.0, 5.0, 2.0, 7.0],
                               x=[0.0, 1.0, 2.0, 3.0], y=[0.0, 1.0, 3.0, 1.0]),
            'empty': dict(),
            'unknown model': dict(u=list(uv[:, 0]), v=list(uv[:, 1]), x=list(xy[:, 0]),
                                  y=list(xy[:, 1]), model='cubic'),
        }
        for what, fields in bad_inputs.items():
            res = _call(ex, client, **fields)
            assert not res.success, what
            assert res.message and 'kept the previous calibration' in res.message, what
            assert math.isnan(res.rms), what
            assert node.store.active is good, what

        # The homography (for a tilted camera) through the same service.
        res = _call(ex, client, u=list(uv[:, 0]), v=list(uv[:, 1]), x=list(xy[:, 0]),
                    y=list(xy[:, 1]), model='homography')
        assert res.success and len(res.coefficients) == 9 and res.rms < 1e-6
    finally:
        rclpy.shutdown(context=context)
