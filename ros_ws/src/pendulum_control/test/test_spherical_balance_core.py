"""The spherical balance core: phases, the fall judged on the estimate, tip updates, stopping."""

import copy
import math

import numpy as np
from pendulum_control.core.phases import IllegalTransitionError, Transition
from pendulum_control.core.spherical_balance import (
    SphericalController,
    TipMeasurement,
    fall_reason,
)
from pendulum_control.core.spherical_lqg import SphericalBalancer
from pendulum_sim.core import spherical_scara as model
from pendulum_sim.core.models import make_params
import pytest

PERIOD = 0.005
UPRIGHT = list(model.THETA0)
REST = [0.0] * 4


@pytest.fixture(scope='module')
def designed():
    return SphericalBalancer(make_params(model, ''), PERIOD, 0.01)


@pytest.fixture
def core(designed):
    return SphericalController(copy.deepcopy(designed), fall_angle=0.3)


def balancing(core, n=1):
    """Armed and answered ``n`` upright states at t = 0, PERIOD, ..."""
    core.arm('test')
    for k in range(n):
        core.answer(k * PERIOD, UPRIGHT, REST)
    return core


def test_idle_answers_zero_without_stepping_the_law(core):
    answer = core.answer(0.25, UPRIGHT, REST)
    assert answer.effort == (0.0, 0.0) and not answer.finished
    assert core.phase == 'idle' and not core.armed
    assert core.t_last == 0.25 and core.balanced_time() == 0.0
    assert not core.balancer.observer.started


def test_arm_then_first_state_balances_and_is_logged(core):
    core.answer(0.1, UPRIGHT, REST)
    assert core.arm('start service')
    assert core.phase == 'armed' and core.armed and core.t0 is None
    core.answer(0.2, UPRIGHT, REST)
    core.answer(0.2 + PERIOD, UPRIGHT, REST)
    assert core.phase == 'balancing' and core.t0 == 0.2
    assert core.machine.log == [Transition(0.1, 'idle', 'armed', 'start service'),
                                Transition(0.2, 'armed', 'balancing', 'first state')]
    assert core.balanced_time() == pytest.approx(PERIOD)
    assert not core.arm('again')          # already commanding: the run goes on
    assert core.phase == 'balancing'


def test_balancing_answers_the_regulator(core):
    balancing(core, 3)
    # Arm 50 mrad off: the regulator pushes it back; the effort is the balancer's.
    off = [0.05, *UPRIGHT[1:]]
    answer = core.answer(3 * PERIOD, off, REST)
    assert answer.effort == tuple(core.balancer.effort)
    assert any(abs(u) > 1e-3 for u in answer.effort)
    assert core.phase == 'balancing' and not answer.finished


@pytest.mark.parametrize('x3,x4,fallen', [
    (0.31, 0.0, True), (0.0, -0.31, True), (-0.5, 0.5, True), (math.nan, 0.0, True),
    (0.29, -0.29, False), (0.0, 0.0, False),
])
def test_the_fall_is_judged_on_the_estimate(core, x3, x4, fallen):
    balancing(core, 2)
    core.balancer.observer.x[2:4] = (x3, x4)   # the estimate, whatever the truth
    answer = core.answer(2 * PERIOD, UPRIGHT, REST)
    assert (core.phase == 'fallen') is fallen
    assert answer.finished is fallen
    if fallen:
        assert answer.effort == (0.0, 0.0)
        assert core.armed                      # still answering: lockstep goes on
        last = core.machine.log[-1]
        assert last.source == 'balancing' and last.t == 2 * PERIOD
        assert last.reason == fall_reason(core.balancer.x_hat, 0.3)


@pytest.mark.parametrize('x3_true', [0.5, -1.0, math.pi / 2])
def test_a_true_pendulum_far_off_does_not_count_if_the_estimate_is_upright(core, x3_true):
    """The rig cannot see the truth: only the encoders and the tip reach the observer."""
    balancing(core, 2)
    fallen_truth = [UPRIGHT[0], UPRIGHT[1], UPRIGHT[2] + x3_true, UPRIGHT[3]]
    core.answer(2 * PERIOD, fallen_truth, REST)
    assert core.phase == 'balancing'


def test_after_a_fall_the_effort_stays_zero_and_the_law_stays_put(core):
    balancing(core, 2)
    core.balancer.observer.x[2] = 1.0
    core.answer(2 * PERIOD, UPRIGHT, REST)
    steps = core.balancer.observer._k
    for k in range(3, 6):
        answer = core.answer(k * PERIOD, [0.1, *UPRIGHT[1:]], REST)
        assert answer.effort == (0.0, 0.0) and answer.finished
    assert core.balancer.observer._k == steps
    assert core.balanced_time() == pytest.approx(5 * PERIOD)


@pytest.mark.parametrize('answered', [0, 1, 'fallen'])
def test_stop_from_every_commanding_phase(core, answered):
    core.arm('test')
    if answered:
        core.answer(0.0, UPRIGHT, REST)
    if answered == 'fallen':
        core.balancer.observer.x[3] = -0.4
        core.answer(PERIOD, UPRIGHT, REST)
    source = core.phase
    assert core.stop('stop service')
    assert core.phase == 'stopped' and not core.armed
    assert core.machine.log[-1][1:] == (source, 'stopped', 'stop service')
    assert not core.stop('again')              # idempotent
    answer = core.answer(1.0, [0.2, *UPRIGHT[1:]], REST)
    assert answer.effort == (0.0, 0.0) and answer.finished
    assert not core.notify(TipMeasurement(1.0, (0.35, 0.3)))


def test_stop_when_idle_changes_nothing(core):
    assert not core.stop('stop service')
    assert core.phase == 'idle' and not core.machine.log


def test_arming_again_after_a_stop_starts_a_new_run(core):
    balancing(core, 4)
    core.stop('stop service')
    core.answer(1.0, UPRIGHT, REST)
    assert core.arm('start service')
    assert core.machine.log == [Transition(1.0, 'idle', 'armed', 'start service')]
    assert not core.balancer.observer.started and core.tips == 0
    core.answer(1.0 + PERIOD, UPRIGHT, REST)
    assert core.phase == 'balancing' and core.t0 == 1.0 + PERIOD


@pytest.mark.parametrize('lag,applied', [(0, True), (3, True), (-1, False), (1000, False)])
def test_a_tip_measurement_updates_the_observer_at_its_stamp(core, lag, applied):
    balancing(core, 10)
    stamp = (9 - lag) * PERIOD
    tip0 = model.tip_position(model.THETA0, core.balancer.design.params)
    before = core.balancer.x_hat.copy()
    # The tip 5 mm off in x: the estimate moves (pendulum tilted in y about link 2's frame).
    assert core.notify(TipMeasurement(stamp, (tip0[0] + 0.005, tip0[1]))) is applied
    assert core.tips == int(applied)
    assert core.balancer.observer.tip_applied == int(applied)
    moved = not np.allclose(core.balancer.x_hat, before)
    assert moved is applied


def test_a_tip_before_arming_is_not_applied(core):
    core.answer(0.0, UPRIGHT, REST)
    assert not core.notify(TipMeasurement(0.0, (0.35, 0.3)))
    assert core.tips == 0


def test_undeclared_moves_are_refused(core):
    with pytest.raises(IllegalTransitionError, match='idle -> fallen'):
        core.machine.enter(0.0, 'fallen', 'why')
    balancing(core)
    with pytest.raises(IllegalTransitionError, match='balancing -> armed'):
        core.machine.enter(0.0, 'armed', 'why')


@pytest.mark.parametrize('angle', [0.0, -0.1, math.nan, math.inf])
def test_a_bad_fall_angle_is_refused(designed, angle):
    with pytest.raises(ValueError, match='fall_angle'):
        SphericalController(designed, fall_angle=angle)
