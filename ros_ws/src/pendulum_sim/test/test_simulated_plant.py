"""SimulatedPlant.write: every form of a command is checked and saturated alike."""

import math

import numpy as np
from pendulum_sim.core import furuta, spherical_scara
from pendulum_sim.core.hardware import Imperfections, SimulatedPlant
from pendulum_sim.core.models import make_params
import pytest


def plant(**kwargs):
    return SimulatedPlant(furuta, furuta.FurutaParams(), 0.0015, 5.0, **kwargs)


@pytest.mark.parametrize('effort', [(7.5,), [7.5], np.array([7.5]), (np.float64(7.5),), [7]])
def test_a_command_is_saturated_whatever_its_form(effort):
    hw = plant()
    applied = hw.write(effort)
    assert isinstance(applied, np.ndarray) and applied.tolist() == [min(float(effort[0]), 5.0)]
    hw.advance()
    assert hw.applied_effort.tolist() == [applied[0], 0.0]
    assert hw.read().effort.tolist() == [applied[0], 0.0]


@pytest.mark.parametrize('effort', [(math.nan,), (math.inf,), (-math.inf,), (1.0, 2.0), ()])
def test_a_bad_tuple_is_refused_and_not_applied(effort):
    hw = plant()
    hw.write((1.0,))
    with pytest.raises(ValueError):
        hw.write(effort)
    hw.advance()
    assert hw.applied_effort.tolist() == [1.0, 0.0]


def test_a_dropped_command_returns_the_one_in_force():
    hw = plant(imperfections=Imperfections(command_drop_probability=0.99, seed=1))
    assert hw.write((2.0,)).tolist() == [0.0]
    assert hw.dropped == 1


def test_efforts_of_a_multi_input_model_land_on_the_actuated_joints():
    model = spherical_scara
    hw = SimulatedPlant(model, make_params(model, ''), 0.005, 20.0)
    hw.write((3.0, -30.0))
    hw.advance()
    effort = hw.applied_effort
    assert effort[list(model.ACTUATED)].tolist() == [3.0, -20.0]
    assert effort.sum() == -17.0


def test_an_actuated_joint_after_a_passive_one_gets_its_effort():
    from types import SimpleNamespace
    model = SimpleNamespace(NAME='test', JOINT_NAMES=('passive', 'motor'), ACTUATED=(1,),
                            default_initial_state=lambda: np.zeros(4),
                            dynamics=lambda t, x, u, p: np.zeros(4))
    hw = SimulatedPlant(model, None, 0.01, 2.0)
    hw.write((5.0,))
    hw.advance()
    assert hw.applied_effort.tolist() == [0.0, 2.0]
