"""The spherical experiment's camera chain as a loop sensor (pendulum_bringup.core)."""

from types import SimpleNamespace

import numpy as np
from pendulum_bringup.core.spherical_camera import CameraTipSensor, calibrate_commanded_grid
from pendulum_control.core.loop import Answer, run_closed_loop
from pendulum_control.core.spherical_balance import TipMeasurement
from pendulum_sim.core import spherical_scara as model
from pendulum_sim.core.camera import FastRenderer, camera_from_params
from pendulum_sim.core.hardware import SimulatedPlant
from pendulum_sim.core.models import make_params
from pendulum_vision.core.detection import DetectorConfig
import pytest

PERIOD = 0.005
CAMERA = dict(width=320, height=240, fx=400.0, fy=400.0, position=[0.35, 0.30, 1.5],
              noise_sigma=2.0)
PARAMS = make_params(model, '')


@pytest.fixture(scope='module')
def chain():
    """Renderer, detector and a calibration fitted with exact kinematics."""
    renderer = FastRenderer(camera_from_params(CAMERA), np.random.default_rng(3), 2.0)
    detector = DetectorConfig()
    cal = calibrate_commanded_grid(renderer, detector, PARAMS, PARAMS, 5, 0.1, 0.01)
    return renderer, detector, cal


def sensor(chain, rate=100.0, latency=0.01):
    renderer, detector, cal = chain
    return CameraTipSensor(renderer, detector, cal, 0.01, PERIOD, rate, latency)


def plant_at(tick, tilt=(0.02, -0.01)):
    x = np.zeros(8)
    x[:4] = model.THETA0
    x[2:4] += tilt
    return SimpleNamespace(x=x, t=tick * PERIOD, params=PARAMS)


def test_the_grid_calibration_with_exact_kinematics_is_sub_millimetre(chain):
    _, _, cal = chain
    assert cal.rms < 3e-4


@pytest.mark.parametrize('rate,latency,every,late', [
    (100.0, 0.01, 2, 2), (200.0, 0.005, 1, 1), (100.0, 0.0, 2, 0), (100.0, 0.012, 2, 3),
    (60.0, 0.01, 3, 2),
])
def test_frames_every_camera_period_due_after_the_latency(chain, rate, latency, every, late):
    s = sensor(chain, rate, latency)
    assert (s.frame_every, s.latency_ticks) == (every, late)
    for tick in range(3 * every):
        plant = plant_at(tick)
        events = s.observe(plant, tick, None)
        if tick % every:
            assert events == []
            continue
        (due, tip), = events
        assert due == tick + late
        assert isinstance(tip, TipMeasurement) and tip.stamp == plant.t
        true = model.tip_position(plant.x[:4], PARAMS)[:2]
        assert np.hypot(*(np.array(tip.xy) - true)) < 1e-3
    assert s.frames == 3 and s.lost_frames == 0


def test_a_marker_out_of_view_is_a_lost_frame(chain):
    s = sensor(chain)
    plant = plant_at(0)
    plant.x[0] += 2.0   # the arm swung far out: the tip leaves the 320x240 view
    assert s.observe(plant, 0, None) == []
    assert s.frames == 1 and s.lost_frames == 1


@pytest.mark.parametrize('period,rate,latency', [(0.0, 100.0, 0.01), (PERIOD, 0.0, 0.01),
                                                 (PERIOD, 100.0, -0.01)])
def test_bad_timing_is_refused(chain, period, rate, latency):
    renderer, detector, cal = chain
    with pytest.raises(ValueError, match='CameraTipSensor'):
        CameraTipSensor(renderer, detector, cal, 0.01, period, rate, latency)


class Recorder:
    """A controller answering zero and logging what reached it, in order."""

    def __init__(self):
        self.seen = []

    def answer(self, t, position, velocity):
        self.seen.append(('answer', round(t / PERIOD)))
        return Answer((0.0, 0.0))

    def notify(self, event):
        self.seen.append(('tip', round(event.stamp / PERIOD)))


def test_in_the_loop_a_frame_reaches_the_controller_before_the_answer_it_is_due_at(chain):
    x0 = np.zeros(8)
    x0[:4] = model.THETA0
    plant = SimulatedPlant(model, PARAMS, PERIOD, 20.0, x0=x0)
    rec = Recorder()
    run_closed_loop(plant, rec, [sensor(chain)], max_ticks=7)
    # Frames at ticks 0, 2, 4, 6; each due two ticks later, before that tick's answer.
    assert rec.seen == [('answer', 0), ('answer', 1), ('tip', 0), ('answer', 2), ('answer', 3),
                        ('tip', 2), ('answer', 4), ('answer', 5), ('tip', 4), ('answer', 6)]
