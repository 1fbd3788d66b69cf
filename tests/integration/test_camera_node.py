"""The camera node: frames in plant time at its rate, with its latency, showing the tip."""

import math
import os

from builtin_interfaces.msg import Time
import numpy as np
from pendulum_common.qos import STATE_QOS
from pendulum_sim.camera_node import CameraNode
from pendulum_sim.core import spherical_scara as model
from pendulum_vision.core.detection import DetectorConfig, detect_marker
from pendulum_vision.vision_node import image_to_array
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, JointState


@pytest.fixture
def isolated_env(monkeypatch):
    """A private context on a ROS domain of its own: other runs on this machine (other
    developers' plants and controllers on the default domain) must not cross-talk with the
    loop under test."""
    from harness import RosTestEnv
    monkeypatch.setenv('ROS_DOMAIN_ID', str(40 + os.getpid() % 60))
    env = RosTestEnv()
    try:
        yield env
    finally:
        env.close()



def test_frames_rate_latency_stamp_and_content(isolated_env):
    env = isolated_env
    cam = env.add(CameraNode(context=env.context, parameter_overrides=[
        Parameter('rate', value=200.0), Parameter('latency', value=0.012)]))
    peer = env.node('peer')
    images, infos = [], []
    last_state = {}

    def on_image(msg):
        images.append((msg, last_state['t']))

    peer.create_subscription(Image, '/camera/image_raw', on_image, qos_profile_sensor_data)
    peer.create_subscription(CameraInfo, '/camera/camera_info', infos.append,
                             qos_profile_sensor_data)
    pub = peer.create_publisher(JointState, 'joint_states', STATE_QOS)
    env.spin_until(lambda: pub.get_subscription_count() >= 1
                   and cam.count_subscribers('/camera/image_raw') >= 1, 10.0, 'discovery')
    p = model.SphericalScaraParams()
    qs = {}
    for k in range(60):  # 60 states at 1 ms: 0.06 s of plant time
        t = 100.0 + k * 1e-3
        q = [0.01 * math.sin(k / 10), math.pi / 2, math.pi / 2 + 0.02 * math.cos(k / 7), 0.01]
        msg = JointState(name=list(model.JOINT_NAMES), position=q)
        msg.header.stamp = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
        qs[k] = q
        last_state['t'] = t
        pub.publish(msg)
        env.spin_until(lambda k=k: cam.states > k, 5.0, f'state {k} at the camera')
    env.spin_until(lambda: len(images) >= cam.frames and len(infos) >= cam.frames, 5.0,
                   'the frames')
    # Exposures every 5 ms from 100.000 s; those exposed at or before 100.059 - 0.012 published.
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m, _ in images]
    assert len(stamps) == 10
    assert np.allclose(np.diff(stamps), 0.005, atol=1e-6)
    assert abs(stamps[0] - 100.0) < 1e-6
    for (m, t_pub), t in zip(images, stamps, strict=True):
        assert t_pub - t >= 0.012 - 1e-6          # the latency, in plant time
        assert m.encoding == 'mono8' and (m.width, m.height) == (640, 480)
        k = int(round((t - 100.0) * 1e3))
        tip = model.tip_position(np.array(qs[k]), p)
        u, v = cam.camera.project(tip)[0]
        d = detect_marker(image_to_array(m), DetectorConfig())
        assert d.found and math.hypot(d.u - u, d.v - v) < 0.2   # well under a pixel
    info = infos[0]
    assert info.distortion_model == 'plumb_bob' and info.width == 640
    assert info.header.stamp == images[0][0].header.stamp
