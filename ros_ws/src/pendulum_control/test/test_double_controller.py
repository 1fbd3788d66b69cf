"""The double pendulum controller core: goal start, repeats, non-finite efforts, the finish rule,
and the closed loop on it equal to the plant node's lockstep order written out."""

import math

import numpy as np
from numpy.testing import assert_array_equal
from pendulum_control.core.double_controller import DoubleController
from pendulum_control.core.double_transfer import DoubleTransfer
from pendulum_control.core.loop import run_closed_loop
from pendulum_sim.core import double_furuta as df
from pendulum_sim.core.hardware import Imperfections, SimulatedPlant
import pytest

P = df.DoubleFurutaParams()
PERIOD = 0.005


def controller(hold_time=math.inf):
    return DoubleController(lambda: DoubleTransfer(P), hold_time)


def reading(name, d1=0.01):
    x = df.EQUILIBRIA[name].copy()
    x[1] += d1
    return list(x[:3]), list(x[3:])


def test_unarmed_answers_zero_and_is_not_finished():
    c = controller()
    a = c.answer(0.0, *reading('DD'))
    assert a.effort == (0.0,) and not a.finished and not c.armed
    assert c.machine.phase == 'idle'


def test_a_requested_transfer_starts_at_the_next_reading_and_steps_it():
    c = controller()
    c.answer(0.0, *reading('DD'))
    c.request('DD-UD-UU')
    assert not c.armed                              # not before a reading
    a = c.answer(0.25, *reading('DD'))
    assert c.armed and c.t_start == 0.25
    assert c.machine.log[0].t == 0.25 and c.machine.phase == 'swing_up'
    assert a.effort[0] != 0.0 and not a.finished and not a.repeat


def test_a_chain_the_state_cannot_start_is_refused_once():
    c = controller()
    c.request('UD-UU')
    a = c.answer(0.0, *reading('DD'))
    assert a.finished and not c.armed
    why = c.take_refusal()
    assert 'starts at UD' in why and c.take_refusal() == ''
    assert c.machine.phase == 'aborted' and c.machine.abort_reason == why


def test_a_refused_goal_while_armed_aborts_the_hold_and_says_why():
    c = controller()
    c.request('DD-UD')
    c.answer(0.0, *reading('DD'))
    c.machine.abort(0.0, 'earlier')
    c.request('XX')
    a = c.answer(0.005, *reading('DD'))
    assert c.armed and a.finished and a.effort == (0.0,)
    assert 'unknown equilibrium' in c.machine.abort_reason


def test_an_exactly_repeated_reading_is_answered_again_without_a_step():
    c = controller()
    c.request('DD-UD')
    first = c.answer(0.0, *reading('DD'))
    steps = []
    step = c.machine.step
    c.machine.step = lambda t, x: steps.append(t) or step(t, x)
    again = c.answer(0.0, *reading('DD'))
    assert again.repeat and again.effort == first.effort and not steps
    c.answer(0.005, *reading('DD'))
    assert steps == [0.005]


def test_a_non_finite_effort_aborts_and_commands_zero():
    c = controller()
    c.request('DD-UD')
    c.answer(0.0, *reading('DD'))
    c.machine.step = lambda t, x: math.nan
    a = c.answer(0.005, *reading('DD'))
    assert a.effort == (0.0,) and a.finished
    assert c.machine.phase == 'aborted' and c.machine.abort_reason == 'non-finite effort'


@pytest.mark.parametrize('hold_time,due_tick', [(0.0, 0), (0.02, 4), (math.inf, None)])
def test_the_result_is_due_once_the_final_target_is_held_hold_time(hold_time, due_tick):
    """A one-target chain at its target: the hold starts at once, the result comes after
    ``hold_time`` (never with inf); the machine keeps answering after it."""
    c = controller(hold_time)
    c.request('UD')
    finished = [c.answer(k * PERIOD, *reading('UD', 0.0)).finished for k in range(8)]
    assert finished.index(True) == due_tick if due_tick is not None else not any(finished)
    assert c.succeeded == (due_tick is not None) and c.machine.phase == 'stabilize_UD'


def test_not_due_before_the_last_leg():
    c = controller(0.0)
    c.request('UD-UU')
    assert not any(c.answer(k * PERIOD, *reading('UD', 0.0)).finished for k in range(8))
    assert not c.machine.final_leg and not c.succeeded


def plant(seed):
    imp = Imperfections(encoder_counts=2048, position_noise_std=0.001, velocity_noise_std=0.05,
                        actuation_delay=PERIOD, command_drop_probability=0.05,
                        parameter_mismatch=0.1, seed=seed)
    x0 = df.EQUILIBRIA['DD'].copy()
    x0[1] += 0.05
    return SimulatedPlant(df, P, PERIOD, 200.0, imp, x0=x0, substeps=2)


@pytest.mark.parametrize('seed', [3, 7])
def test_the_loop_on_the_core_is_the_lockstep_node_order(seed):
    """read, the goal started and stepped at the first reading, write, advance: the order of
    the lockstep plant node and the controller node, written out."""
    ref, m = plant(seed), DoubleTransfer(P)
    r = ref.read()
    m.start(r.time, np.concatenate([r.position, r.velocity]), path='DD-UD-UU')
    efforts = []
    for _ in range(600):
        r = ref.read()
        u = m.step(r.time, np.concatenate([r.position, r.velocity]))
        efforts.append(u)
        ref.write([u])
        ref.advance()
    hw, c = plant(seed), controller()
    c.request('DD-UD-UU')
    result = run_closed_loop(hw, c, max_ticks=600, record_every=1)
    assert result.stop == 'tick limit'
    assert_array_equal(result.trace.effort[:, 0], efforts)
    assert_array_equal(hw.x, ref.x)
    assert c.machine.log == m.log and hw.dropped == ref.dropped
