"""The ``vision`` node: tip marker detection and camera -> workspace mapping.

Subscribes ``/camera/image_raw`` (sensor_msgs/Image, mono8, sensor-data QoS), publishes
``/vision/tip`` (geometry_msgs/PointStamped [m], frame 'workspace', the image's stamp) and latches
the active calibration as YAML on ``/vision/calibration`` (std_msgs/String, transient local).
Offers ``/vision/calibrate`` (pendulum_msgs/srv/Calibrate) when pendulum_msgs is available.
The science lives in :mod:`pendulum_vision.core`.
"""

from collections.abc import Sequence
import math
import os
import sys
from typing import Any

from geometry_msgs.msg import PointStamped
import numpy as np
from pendulum_common.node_main import run_node
from pendulum_common.params import ParameterSpec, declare_all, specs_from_dataclass
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import Image
from std_msgs.msg import String

from pendulum_vision.core.calibration import (
    MODELS,
    Calibration,
    CalibrationError,
    CalibrationStore,
)
from pendulum_vision.core.detection import (
    DEFAULT_ROI_MARGIN,
    Detection,
    DetectorConfig,
    MarkerTracker,
)

PARAMETERS = [
    ParameterSpec('calibration_file', '', 'calibration YAML loaded at start and written by the '
                  'calibrate service'),
    ParameterSpec('model', 'affine', 'default model of the calibrate service', choices=MODELS),
    ParameterSpec('min_points', 3, 'fewest points the calibrate service accepts (25 by the '
                  'paper)', range=(3, math.inf)),
    # The default's derivation is DEFAULT_ROI_MARGIN's (docs/vision.md): a falling tip at the
    # spherical experiment's 100 Hz.
    ParameterSpec('roi_margin', DEFAULT_ROI_MARGIN, 'largest plausible motion of the marker '
                  'between two frames [px]: the search region around the last detection (0: '
                  'search every frame whole)', range=(0.0, 10000.0), runtime=True),
]
# The detector's tunables the node exposes, with the units and ranges DetectorConfig enforces.
_DETECTOR_NAMES = ('threshold', 'min_area', 'max_area', 'ambiguity_ratio', 'merge_radius',
                   'min_fill')
DETECTOR_PARAMETERS = [s for s in specs_from_dataclass(DetectorConfig)
                       if s.name in _DETECTOR_NAMES]
_DETECTOR_PARAMS = {s.name: s.default for s in DETECTOR_PARAMETERS}


def image_to_array(msg: Image) -> np.ndarray:
    """A mono8 ``sensor_msgs/Image`` as a (height, width) uint8 view (honours ``step``)."""
    if msg.encoding not in ('mono8', '8UC1'):
        raise ValueError(f'expected mono8, got {msg.encoding!r}')
    if msg.step < msg.width or len(msg.data) < msg.step * msg.height:
        raise ValueError('image data shorter than step * height')
    buf = np.frombuffer(bytes(msg.data), dtype=np.uint8, count=msg.step * msg.height)
    return buf.reshape(msg.height, msg.step)[:, : msg.width]


class VisionNode(Node):
    """Detect the tip marker and publish its workspace position."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('vision', **kwargs)
        declare_all(self, PARAMETERS + DETECTOR_PARAMETERS)
        self._config = self._detector_config({})  # ValueError: one line, exit 2 (run_node)
        self._tracker = MarkerTracker(self._config, self.get_parameter('roi_margin').value)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.store = CalibrationStore()
        self.frames = 0
        self.misses = 0
        latched = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._cal_pub = self.create_publisher(String, '/vision/calibration', latched)
        self._tip_pub = self.create_publisher(PointStamped, '/vision/tip', 10)
        self.create_subscription(Image, '/camera/image_raw', self._on_image,
                                 qos_profile_sensor_data)

        path = self.get_parameter('calibration_file').value
        if path and not os.path.exists(path):
            self.get_logger().info(f'no calibration at {path} yet: call /vision/calibrate')
        elif path:
            try:
                self.store.load(path)
                self.get_logger().info(f'loaded {self.store.active.model} calibration from {path}')
                self._publish_calibration()
            except CalibrationError as exc:
                self.get_logger().error(f'calibration not loaded: {exc}')
        self._srv = None
        try:
            from pendulum_msgs.srv import Calibrate  # built by another package; optional for now
        except ImportError:
            self.get_logger().warning('pendulum_msgs not importable: /vision/calibrate disabled')
        else:
            self._srv = self.create_service(Calibrate, '/vision/calibrate', self._on_calibrate)

    # -- parameters -----------------------------------------------------------------------------

    def _detector_config(self, overrides):
        values = {n: self.get_parameter(n).value for n in _DETECTOR_PARAMS}
        values.update(overrides)
        return DetectorConfig(**values)

    def _on_set_parameters(self, params):
        overrides = {}
        margin = self._tracker.margin
        for p in params:
            if p.name in _DETECTOR_PARAMS:
                default = _DETECTOR_PARAMS[p.name]
                if p.type_ not in (Parameter.Type.INTEGER, Parameter.Type.DOUBLE):
                    return SetParametersResult(successful=False, reason=f'{p.name}: not a number')
                overrides[p.name] = type(default)(p.value)
            elif p.name == 'model' and p.value not in MODELS:
                return SetParametersResult(successful=False, reason=f'model must be in {MODELS}')
            elif p.name == 'min_points' and (p.type_ != Parameter.Type.INTEGER or p.value < 3):
                return SetParametersResult(successful=False, reason='min_points must be int >= 3')
            elif p.name == 'roi_margin':
                if (p.type_ not in (Parameter.Type.INTEGER, Parameter.Type.DOUBLE)
                        or not (math.isfinite(p.value) and p.value >= 0.0)):
                    return SetParametersResult(successful=False,
                                               reason='roi_margin must be a number >= 0 px')
                margin = float(p.value)
        try:
            config = self._detector_config(overrides)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._config = config
        # A new tracker: the next frame is searched whole with the new settings.
        self._tracker = MarkerTracker(config, margin)
        return SetParametersResult(successful=True)

    # -- callbacks ------------------------------------------------------------------------------

    def process(self, img: np.ndarray) -> tuple[Detection, tuple[float, float] | None]:
        """Detect and map one frame; returns (detection, (x, y) or None).

        The marker is tracked (:class:`MarkerTracker`, ``roi_margin``): frames are searched in a
        region around the previous detection, with the whole-frame result.
        """
        det = self._tracker.detect(img)
        cal = self.store.active
        if not det.found or cal is None:
            return det, None
        return det, cal.to_workspace(det.u, det.v)

    def _on_image(self, msg):
        self.frames += 1
        try:
            img = image_to_array(msg)
        except ValueError as exc:
            self.get_logger().error(f'image dropped: {exc}', throttle_duration_sec=5.0)
            return
        det, xy = self.process(img)
        if xy is None:
            self.misses += 1
            if self.store.active is None:
                self.get_logger().warning('no calibration: tip not published',
                                          throttle_duration_sec=5.0)
            return
        out = PointStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = 'workspace'
        out.point.x, out.point.y = float(xy[0]), float(xy[1])
        out.point.z = 0.0  # the tip plane: eq. (4) assumes the tip's height fixed
        self._tip_pub.publish(out)

    def _publish_calibration(self):
        if self.store.active is not None:
            self._cal_pub.publish(String(data=self.store.active.to_yaml_string()))

    def calibrate(self, u: Sequence[float], v: Sequence[float], x: Sequence[float],
                  y: Sequence[float], model: str = '') -> tuple[Calibration | None, str]:
        """Fit, activate, persist and latch; returns (Calibration or None, message)."""
        model = model or self.get_parameter('model').value
        try:
            cal = self.store.fit(u, v, x, y, model=model,
                                 min_points=self.get_parameter('min_points').value)
        except CalibrationError as exc:
            kept = 'kept the previous calibration' if self.store.active else 'no calibration'
            return None, f'{exc} ({kept})'
        msg = f'{cal.model} fit over {cal.n_points} points, rms {cal.rms * 1e3:.3f} mm'
        path = self.get_parameter('calibration_file').value
        if path:
            try:
                cal.to_yaml(path)
                msg += f', saved to {path}'
            except OSError as exc:
                msg += f', NOT saved ({exc.strerror})'
        self._publish_calibration()
        self.get_logger().info(msg)
        return cal, msg

    def _on_calibrate(self, request, response):
        if not (request.u or request.v or request.x or request.y):
            # Driving the SCARA tip over the grid needs the arm: the spherical orchestrator
            # (pendulum_bringup.spherical_run) collects the 25 points and sends them here.
            response.success, response.rms, response.max_error = False, math.nan, math.nan
            kept = 'kept the previous calibration' if self.store.active else 'no calibration'
            response.message = ('no points given: send the u, v, x, y of the grid (the '
                                f'experiment orchestrator collects them) ({kept})')
            return response
        cal, response.message = self.calibrate(list(request.u), list(request.v),
                                               list(request.x), list(request.y), request.model)
        response.success = cal is not None
        if cal is not None:
            response.coefficients = cal.flat_coefficients
            response.rms, response.max_error = float(cal.rms), float(cal.max_error)
            response.points = int(cal.n_points)
        else:
            response.rms = response.max_error = math.nan
        return response


def main(args: list[str] | None = None) -> int:
    """Run the vision node until interrupted; bad parameters end it with status 2 and one line."""
    return run_node('vision', VisionNode, args)


if __name__ == '__main__':
    sys.exit(main())
