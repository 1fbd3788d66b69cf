"""The phase-machine mechanism and the closed loop every experiment shares."""

import math

import numpy as np
from numpy.testing import assert_array_equal
from pendulum_control.core.loop import Answer, run_closed_loop
from pendulum_control.core.phases import IllegalTransitionError, PhaseMachine, Transition
from pendulum_sim.core import furuta
from pendulum_sim.core.hardware import Imperfections, SimulatedPlant
import pytest

TABLE = {'idle': ['run'], 'run': ['coast', 'done'], 'coast': ['run']}


def machine():
    return PhaseMachine('demo', TABLE, 'idle', final=['done'])


def test_declared_transitions_are_logged_with_time_and_reason():
    m = machine()
    m.enter(0.0, 'run', 'start')
    m.enter(1.5, 'coast', 'energy reached')
    assert m.phase == 'coast' and m.phase_t == 1.5
    assert m.log == [Transition(0.0, 'idle', 'run', 'start'),
                     Transition(1.5, 'run', 'coast', 'energy reached')]
    assert m.phase_times == {'run': 0.0, 'coast': 1.5}
    assert m.elapsed(2.0) == pytest.approx(0.5)


@pytest.mark.parametrize('source,target', [('idle', 'coast'), ('idle', 'done'),
                                           ('coast', 'done')])
def test_an_undeclared_transition_is_refused(source, target):
    m = machine()
    m.phase = source
    with pytest.raises(IllegalTransitionError, match=f'{source} -> {target}'):
        m.enter(0.0, target, 'why')
    assert m.phase == source and not m.log


@pytest.mark.parametrize('phase', ['idle', 'run', 'coast'])
def test_abort_from_every_active_phase_then_idempotent(phase):
    m = machine()
    m.phase = phase
    assert m.abort(2.0, 'operator')
    assert m.phase == 'aborted' and m.finished and m.abort_reason == 'operator'
    assert not m.abort(3.0, 'again')
    assert m.log == [Transition(2.0, phase, 'aborted', 'operator')]


def test_final_phases_are_left_by_nothing():
    m = machine()
    m.enter(0.0, 'run', 'start')
    m.enter(1.0, 'done', 'settled')
    assert m.finished and not m.abort(2.0, 'late')
    with pytest.raises(IllegalTransitionError):
        m.enter(2.0, 'run', 'again')
    with pytest.raises(ValueError, match='final phase'):
        PhaseMachine('bad', {'done': ['run']}, 'idle', final=['done'])


class PD:
    """A base-angle PD law that logs what reaches it, in order."""

    def __init__(self, stop_at=None):
        self.calls = []
        self.stop_at = stop_at

    def answer(self, t, position, velocity):
        self.calls.append(('answer', t))
        u = -2.0 * position[0] - 0.5 * velocity[0]
        return Answer((u,), finished=self.stop_at is not None and t >= self.stop_at)

    def notify(self, event):
        self.calls.append(('notify', event))


class Switch:
    """Reports every third tick an event due two ticks later, with the state it saw."""

    def __init__(self):
        self.seen = []

    def observe(self, plant, tick, previous):
        self.seen.append((tick, plant.t, previous is None))
        if tick % 3 == 0:
            yield tick + 2, ('event', tick)


def plant(**imperfections):
    x0 = furuta.default_initial_state()
    x0[0] = 0.3
    return SimulatedPlant(furuta, furuta.FurutaParams(), 0.0015, 5.0,
                          Imperfections(**imperfections), x0=x0)


@pytest.mark.parametrize('imperfections', [{}, dict(encoder_counts=2048, seed=3,
                                                    command_drop_probability=0.2,
                                                    velocity_noise_std=0.05)])
def test_the_loop_is_the_hand_written_lockstep_loop(imperfections):
    ref, ctrl = plant(**imperfections), PD()
    for _ in range(400):
        r = ref.read()
        ref.write(ctrl.answer(r.time, r.position, r.velocity).effort)
        ref.advance()
    hw = plant(**imperfections)
    result = run_closed_loop(hw, PD(), max_ticks=400, record_every=100)
    assert result.stop == 'tick limit' and result.ticks == 400
    assert_array_equal(hw.x, ref.x)
    assert result.trace.t.shape == (4,) and result.trace.x.shape == (4, 4)
    assert result.t == pytest.approx(399 * 0.0015)


def test_events_reach_the_controller_when_due_and_before_the_answer():
    ctrl, switch = PD(), Switch()
    run_closed_loop(plant(), ctrl, [switch], max_ticks=7)
    assert switch.seen[0] == (0, 0.0, True)
    assert [s[0] for s in switch.seen] == list(range(7))
    answers = [i for i, c in enumerate(ctrl.calls) if c[0] == 'answer']
    notes = {c[1][1]: i for i, c in enumerate(ctrl.calls) if c[0] == 'notify'}
    assert sorted(notes) == [0, 3]             # the tick-6 event is due after the last tick
    assert answers[1] < notes[0] < answers[2]  # due at tick 2, before its answer
    assert answers[4] < notes[3] < answers[5]


def test_a_finished_answer_is_not_applied():
    hw = plant()
    result = run_closed_loop(hw, PD(stop_at=0.003), max_ticks=100)
    assert result.stop == 'finished' and result.ticks == 3
    assert hw.t == pytest.approx(0.003)        # two periods advanced, the third not


def test_a_diverging_plant_ends_the_loop():
    class Blow(PD):
        def answer(self, t, position, velocity):
            return Answer((math.nan,))

    hw = plant()
    hw.write = lambda effort: setattr(hw, 'x', np.full(4, np.nan))
    result = run_closed_loop(hw, Blow(), max_ticks=10)
    assert result.stop == 'diverged' and result.ticks == 1
