"""The spherical balance experiment (seed 001 §II): the SCARA arm balances the pendulum by vision.

Per ``joint_states`` it answers one ``joint_commands`` (the stamp of the state it answers) with
the LQ regulator acting on the observer's estimate (:mod:`pendulum_control.core.spherical_lqg`).
The observer reads only what the paper's rig measures: the two SCARA encoder angles from
``joint_states`` and the tip position the vision node publishes on ``/vision/tip`` (stamped with
the image time, i.e. the plant time of the state the frame shows; applied at that stamp).

Phases, fall rule and observer updates are the core's
(:class:`pendulum_control.core.spherical_balance.SphericalController`): ``idle`` (not
commanding) -> ``armed`` -> ``balancing`` (from the first state) -> ``fallen`` (an estimated
pendulum angle beyond ``fall_angle``: zero torque, still answering so that lockstep goes on);
``stopped`` by the stop service. This node holds the transport.
With ``camera_sync`` (lockstep) a state waits for the camera's reading of a recent state before
it is answered, so the measurement delay in plant time stays bounded whatever the wall-clock
speed of the vision process. Arming: ``autostart`` (at the first state), or the
``spherical/start`` service
(``std_srvs/Trigger``); ``spherical/stop`` disarms. ``~/status``
(``pendulum_msgs/SphericalBalanceStatus``) carries the estimated deviations of Fig. 6 and their
rates, the delay of the last applied tip measurement [s] and the torques.
"""

from __future__ import annotations

import math
import threading
import time
from typing import TYPE_CHECKING

from geometry_msgs.msg import PointStamped
from pendulum_common.core.stamps import to_seconds
from pendulum_common.params import ParameterSpec, declare_all, specs_from_dataclass
from pendulum_common.qos import COMMAND_PUBLISHER_QOS, STATE_QOS, STATUS_PUBLISHER_QOS
from pendulum_msgs.msg import JointCommand, SphericalBalanceStatus
from pendulum_sim.core import spherical_scara
from pendulum_sim.core.models import make_params
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pendulum_control.core.spherical_balance import SphericalController, TipMeasurement
from pendulum_control.core.spherical_lqg import SphericalBalancer, SphericalLqgConfig

if TYPE_CHECKING:
    from rclpy.node import Node

PARAMETERS = [
    ParameterSpec('parameter_set', '', "Controller's nominal spherical_scara parameter set",
                  read_only=True),
    ParameterSpec('period', 0.0015, 'Control period of the design [s] (= the plant period)',
                  range=(1e-4, 0.1), read_only=True),
    ParameterSpec('camera_rate', 200.0, 'Camera frame rate of the design [Hz]',
                  range=(0.1, 2000.0), read_only=True),
    ParameterSpec('history', 0.5, 'Oldest tip measurement still applied [s]',
                  range=(0.01, 10.0), read_only=True),
    ParameterSpec('fall_angle', 0.3, 'Estimated pendulum angle that counts as fallen [rad]',
                  range=(0.01, 1.5), read_only=True),
    ParameterSpec('autostart', False, 'Balance from the first state (no start call needed)',
                  read_only=True),
    ParameterSpec('camera_sync', 0.0, 'Lockstep with the camera: answer a state only once a tip '
                  'reading this recent (plant time) [s] has arrived, or camera_sync_timeout of '
                  'wall time has passed (0: off, the realtime behaviour)', range=(0.0, 10.0),
                  read_only=True),
    ParameterSpec('camera_sync_timeout', 2.0, 'Wall time a state waits for its tip reading [s]',
                  range=(0.001, 60.0), read_only=True),
]
# The design's weights and noise levels, with the units and ranges SphericalLqgConfig
# enforces; read once, at start (the design is computed then).
LQG_PARAMETERS = specs_from_dataclass(SphericalLqgConfig, prefix='lqg.', read_only=True)


class SphericalBalanceExperiment:
    """ROS wiring of :class:`pendulum_control.core.spherical_balance.SphericalController`.

    The phases, the fall rule and the observer's updates are the core's; this class holds the
    transport: subscriptions, services, the camera-synchronised hold (on wall time) and
    publishing.
    """

    name = 'spherical_balance'
    cannot_compose = ('its answers wait on the tip measurements the camera and vision processes '
                      "publish over DDS, which would stall the plant's loop; run it distributed")
    """Why the experiment cannot run in the plant's process."""

    def __init__(self, node: Node) -> None:
        self.node = node
        declare_all(node, PARAMETERS + LQG_PARAMETERS)
        g = lambda n: node.get_parameter(n).value  # noqa: E731
        self.model = make_params(spherical_scara, g('parameter_set'))
        self.config = SphericalLqgConfig.from_dict(
            {s.name[len('lqg.'):]: g(s.name) for s in LQG_PARAMETERS})
        self.period = g('period')
        self.core = SphericalController(
            SphericalBalancer(self.model, self.period, 1.0 / g('camera_rate'), self.config,
                              history_s=g('history')),
            fall_angle=g('fall_angle'))
        self.camera_sync = g('camera_sync')
        self.sync_timeout = g('camera_sync_timeout')
        self._held = None          # (state msg, wall time) waiting for its tip reading
        self._newest_tip = -math.inf
        self.sync_timeouts = 0
        node.add_on_set_parameters_callback(self._on_set_parameters)

        self._lock = threading.Lock()
        self._n_states = 0
        self._cmd = JointCommand()
        self._cmd_pub = node.create_publisher(JointCommand, 'joint_commands',
            COMMAND_PUBLISHER_QOS)
        self._status_pub = node.create_publisher(SphericalBalanceStatus, '~/status',
            STATUS_PUBLISHER_QOS)
        node.create_subscription(JointState, 'joint_states', self._on_state, STATE_QOS)
        node.create_subscription(PointStamped, '/vision/tip', self._on_tip, 50)
        node.create_service(Trigger, 'spherical/start', self._on_start)
        node.create_service(Trigger, 'spherical/stop', self._on_stop)
        if self.camera_sync > 0:
            node.create_timer(0.01, self._check_held)
        if g('autostart'):
            self.arm('autostart')

    @property
    def balancer(self) -> SphericalBalancer:
        """The core's LQ regulator and observer."""
        return self.core.balancer

    @property
    def phase(self) -> str:
        """The core's phase (``idle``, ``armed``, ``balancing``, ``fallen``, ``stopped``)."""
        return self.core.phase

    @property
    def armed(self) -> bool:
        """Whether the controller commands (armed, balancing or fallen)."""
        return self.core.armed

    def _on_set_parameters(self, params):
        for p in params:
            if p.name.startswith('lqg.'):
                return SetParametersResult(successful=False,
                                           reason='lqg.* are read at start (the design)')
        return SetParametersResult(successful=True)

    # -- the experiment -------------------------------------------------------------------------
    def arm(self, reason: str = 'start service') -> bool:
        """Start a new run of the core; False if it was already commanding."""
        with self._lock:
            if not self.core.arm(reason):
                return False
            self._held = None
            self._newest_tip = -math.inf
        self.node.get_logger().info('spherical balance armed')
        return True

    def _on_start(self, request, response):
        if self.arm('start service'):
            response.success, response.message = True, 'balancing'
        else:
            response.success, response.message = False, 'already balancing'
        return response

    def _on_stop(self, request, response):
        with self._lock:
            was = self.core.stop('stop service')
        response.success, response.message = was, 'stopped' if was else 'was not balancing'
        return response

    def _on_tip(self, msg):
        t = to_seconds(msg.header.stamp)
        with self._lock:
            self.core.notify(TipMeasurement(t, (msg.point.x, msg.point.y)))
            self._newest_tip = max(self._newest_tip, t)
        self._check_held()

    # -- camera-synchronised lockstep -------------------------------------------------------------
    # In lockstep the plant advances as fast as the controller answers, while the vision process
    # detects on wall time: without care, plant time runs ahead of the measurements by however
    # much a loaded machine stalls the detector. With camera_sync > 0 a state is answered only
    # once a tip reading stamped at most camera_sync before it has arrived (the camera's latency
    # plus one frame period is enough: the camera publishes that frame on receiving the same
    # state, so nothing waits in a circle), bounding the delay the observer sees in plant time.
    # The first state of a run is answered at once: it is the one the run is counted from.
    def _tip_ready(self, t):
        t0 = self.core.t0
        if t0 is None or t - self.camera_sync < t0:
            return True
        return self._newest_tip >= t - self.camera_sync - 1e-9

    def _check_held(self):
        held = self._held
        if held is None:
            return
        msg, since = held
        t = to_seconds(msg.header.stamp)
        timed_out = time.monotonic() - since > self.sync_timeout
        if self._tip_ready(t) or timed_out:
            if timed_out:
                self.sync_timeouts += 1
            self._held = None
            self._answer(msg)

    def _on_state(self, msg):
        if len(msg.position) != len(spherical_scara.JOINT_NAMES):
            return  # not a spherical plant's state
        if self.camera_sync > 0 and self.core.armed:
            t = to_seconds(msg.header.stamp)
            if self._held is not None:   # a newer state: the plant moved on (realtime)
                self._held = None
            if not self._tip_ready(t):
                self._held = (msg, time.monotonic())
                return
        self._answer(msg)

    def _answer(self, msg):
        t = to_seconds(msg.header.stamp)
        with self._lock:
            commanding = self.core.armed
            before = self.core.phase
            answer = self.core.answer(t, msg.position, msg.velocity)
            t0 = self.core.t0
        if not commanding:
            return
        if before != 'fallen' and self.core.phase == 'fallen':
            self.node.get_logger().warning(
                f'pendulum fell at t={t - t0:.2f} s ({self.core.machine.log[-1].reason})')
        cmd = self._cmd
        cmd.header.stamp = self.node.get_clock().now().to_msg()
        cmd.state_stamp = msg.header.stamp
        cmd.effort = list(answer.effort)  # the actuated joints (ACTUATED)
        self._cmd_pub.publish(cmd)
        self._n_states += 1
        if self._n_states % self.node.get_parameter('status_decimation').value == 0:
            self._publish_status(msg.header.stamp)

    def balanced_time(self) -> float:
        """Plant time balanced so far [s] (0 before the start)."""
        return self.core.balanced_time()

    def _publish_status(self, stamp):
        with self._lock:
            x = self.balancer.x_hat.copy()
            u = self.balancer.effort.copy()
            obs = self.balancer.observer
            age = obs.last_tip_delay
            tips = obs.tip_applied
            phase, armed = self.phase, self.armed
        p = self.model
        msg = SphericalBalanceStatus()
        msg.header.stamp = stamp
        msg.phase = phase
        msg.armed = armed
        # Pendulum energy about its pivot, from the estimate (upright at rest: mp g lp).
        w = x[6:8]
        msg.energy = float(0.5 * p.Jp * (w @ w) + p.mp * p.g * p.lp * math.cos(x[2])
                           * math.cos(x[3]))
        msg.energy_reference = float(p.mp * p.g * p.lp)
        msg.x3, msg.x4, msg.x3_rate, msg.x4_rate = (float(v) for v in (x[2], x[3], x[6], x[7]))
        msg.tip_delay = float(age) if math.isfinite(age) else -1.0
        msg.tips_applied = int(tips)
        msg.tip_speed = float(p.l * math.hypot(x[6], x[7]))
        msg.effort = [float(v) for v in u]
        self._status_pub.publish(msg)
