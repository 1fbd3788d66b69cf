"""Seed 001 §II in lockstep, in-process: plant -> camera frames -> vision -> LQ + observer -> plant.

The whole loop of the paper's Fig. 5: the spherical pendulum on the SCARA arm is balanced from a
perturbed start using only the SCARA encoder angles and the tip position the vision node detects
in the camera's frames (calibrated first through ``/vision/calibrate``). In-process lockstep runs
slowly on the loaded test machine, so the plant runs at a 5 ms period with a 100 Hz, 320x240
camera (the realtime defaults are 1.5 ms and 200 Hz).
"""

import math
import time

import numpy as np
from pendulum_common.qos import STATE_QOS
from pendulum_control.controller_node import ControllerNode
from pendulum_msgs.srv import Calibrate
from pendulum_sim.camera_node import CameraNode
from pendulum_sim.core import spherical_scara as model
from pendulum_sim.core.camera import FastRenderer
from pendulum_sim.plant_node import PlantNode
from pendulum_vision.core.calibration import grid_points
from pendulum_vision.core.detection import DetectorConfig, detect_marker
from pendulum_vision.vision_node import VisionNode
import pytest
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

PERIOD = 0.005
CAMERA = dict(rate=100.0, latency=0.01, width=320, height=240, fx=400.0, fy=400.0)
START = [0.0, math.pi / 2, math.pi / 2 + 0.04, -0.03]   # 40 mrad and 30 mrad off upright
BALANCE_S = 30.0
SYNC = CAMERA['latency'] + 1.0 / CAMERA['rate'] + PERIOD

def calibration_points(camera, rng):
    """The 5x5 grid of tip positions around the operating point, rendered and detected."""
    p = model.SphericalScaraParams()
    tip0 = model.tip_position(model.THETA0, p)
    xy = grid_points(5, (-0.1, 0.1, -0.1, 0.1)) + tip0[:2]
    renderer = FastRenderer(camera, rng, camera.noise_sigma)
    uv = []
    for x, y in xy:
        d = detect_marker(renderer.render((x, y, tip0[2]), 0.01), DetectorConfig())
        assert d.found, d.reason
        uv.append((d.u, d.v))
    uv = np.array(uv)
    return uv[:, 0], uv[:, 1], xy[:, 0], xy[:, 1]


@pytest.mark.slow
def test_lockstep_balance_through_camera_frames(ros_env, tmp_path):
    env = ros_env
    plant = PlantNode(context=env.context, parameter_overrides=[
        Parameter('model', value='spherical_scara'),
        Parameter('clock_mode', value='lockstep'),
        Parameter('period', value=PERIOD),
        Parameter('initial_position', value=START),
        Parameter('max_effort', value=20.0),
        Parameter('watchdog_timeout', value=0.5),
        Parameter('lockstep_timeout', value=30.0),
    ])
    env.add(plant)
    assert plant.trigger_configure() == TransitionCallbackReturn.SUCCESS
    camera = env.add(CameraNode(context=env.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in CAMERA.items()]))
    vision = env.add(VisionNode(context=env.context, parameter_overrides=[
        Parameter('calibration_file', value=str(tmp_path / 'calibration.yaml'))]))
    controller = env.add(ControllerNode(context=env.context, parameter_overrides=[
        Parameter('experiment', value='spherical_balance'),
        Parameter('period', value=PERIOD),
        Parameter('camera_rate', value=CAMERA['rate']),
        Parameter('autostart', value=True),
        Parameter('status_decimation', value=20),
        # Camera-synchronised lockstep: a state waits for the frame of latency + a period ago.
        Parameter('camera_sync', value=SYNC),
    ]))
    probe = env.node('probe')
    states = []
    probe.create_subscription(JointState, 'joint_states', lambda m: states.append(
        (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, *m.position[:4])), STATE_QOS)

    # Calibration first, through the service (25 points rendered by the camera model).
    client = probe.create_client(Calibrate, '/vision/calibrate')
    env.spin_until(lambda: client.service_is_ready(), 10.0, 'the calibrate service')
    u, v, x, y = calibration_points(camera.camera, np.random.default_rng(5))
    future = client.call_async(Calibrate.Request(u=list(u), v=list(v), x=list(x), y=list(y),
                                                 model='affine'))
    env.spin_until(future.done, 10.0, 'the calibration')
    res = future.result()
    assert res.success, res.message
    assert res.points == 25 and res.rms < 2e-4      # well under a millimetre
    assert (tmp_path / 'calibration.yaml').exists()

    env.spin_until(lambda: probe.count_subscribers('/joint_states') >= 3, 10.0, 'subscribers')
    t_wall = time.monotonic()
    plant.trigger_activate()
    env.spin_until(lambda: states and states[-1][0] - states[0][0] >= BALANCE_S, 360.0,
                   f'{BALANCE_S} s of plant time')
    wall = time.monotonic() - t_wall
    plant.trigger_deactivate()

    exp = controller.experiment
    traj = np.array(states)
    dev = traj[:, 3:5] - [math.pi / 2, 0.0]
    late = traj[:, 0] - traj[0, 0] > 10.0
    obs = exp.balancer.observer
    print(f'\nbalanced {traj[-1, 0] - traj[0, 0]:.1f} s plant time in {wall:.0f} s wall; '
          f'frames {camera.frames}, tips applied {obs.tip_applied}, dropped {obs.tip_dropped}, '
          f'max delay {obs.max_tip_delay:.3f} s, max |x3|,|x4| after 10 s '
          f'{np.abs(dev[late]).max(0)}')
    assert exp.phase == 'balancing', f'phase {exp.phase}'
    assert not plant.fault
    assert np.abs(dev).max() < 0.1                       # never near falling
    assert np.abs(dev[late]).max() < 0.01                # within 10 mrad after 10 s
    assert camera.frames >= 0.9 * BALANCE_S * CAMERA['rate']
    assert exp.balancer.observer.tip_applied >= 0.8 * BALANCE_S * CAMERA['rate']
    assert vision.store.active is not None
    # The delay the observer saw stayed within the synchronisation window, never timed out.
    assert exp.balancer.observer.max_tip_delay <= SYNC + 1e-9
    assert exp.sync_timeouts == 0
