"""The command gate: acceptance, saturation, the stale-command watchdog, e-stop and reset.

Every test passes the steady-clock time in itself (``now``, seconds): nothing sleeps, and
every watchdog boundary is exact.
"""

import math

import numpy as np
from pendulum_sim.core.command_gate import BEFORE_RESET, STALE_STATE, CommandGate, Verdict
import pytest

TIMEOUT = 0.01  # [s] the watchdog_timeout of every gate here (the plant's default)


def make_gate(n_inputs=1, max_effort=3.0, answer_current_state=False):
    """A gate of ``n_inputs`` actuated joints saturating at ``max_effort`` [N m]."""
    return CommandGate(n_inputs, max_effort, TIMEOUT, answer_current_state)


# -- acceptance and rejection -------------------------------------------------------------
@pytest.mark.parametrize('effort,reason', [
    ([float('nan')], 'non-finite'),
    ([float('inf')], 'non-finite'),
    ([-float('inf')], 'non-finite'),
    ([1.0, 2.0], 'must have 1 entry, got 2'),
    ([], 'must have 1 entry, got 0'),
])
def test_a_malformed_command_is_rejected_counted_and_never_applied(effort, reason):
    """Wrong length or a non-finite entry: rejected with the reason, counted, not applied.

    Parameters
    ----------
    effort : list of float
        The malformed command.
    reason : str
        A part of the rejection's reason.
    """
    gate = make_gate()
    verdict = gate.offer(effort, 0, now=1.0)
    assert not verdict.accepted and reason in verdict.rejected
    assert gate.counts['rejected'] == 1 and gate.counts['received'] == 1
    assert reason in gate.last_reject_reason
    assert gate.take() is None and gate.counts['applied'] == 0
    assert not gate.armed  # a rejected command does not arm the watchdog


def test_a_repeated_rejection_is_new_only_the_first_time():
    """One log line per change of reason, however often a controller repeats its mistake."""
    gate = make_gate()
    first, again = (gate.offer([math.nan], 0, 1.0) for _ in range(2))
    other = gate.offer([1.0, 2.0], 0, 1.0)
    assert [v.new_reason for v in (first, again, other)] == [True, False, True]
    assert gate.counts['rejected'] == 3


@pytest.mark.parametrize('n_inputs,effort', [(1, [0.5]), (2, [0.5, -1.0]), (3, [0.0, 1.0, 2.0])])
def test_a_well_formed_command_is_accepted_and_applied_once(n_inputs, effort):
    """Accepted, it arms the watchdog and is applied at the next tick only (then held).

    Parameters
    ----------
    n_inputs : int
        Actuated joints of the rig.
    effort : list of float
        A command within the saturation.
    """
    gate = make_gate(n_inputs)
    assert gate.offer(effort, 0, now=1.0) == Verdict(True)
    assert gate.armed and gate.has_pending
    np.testing.assert_array_equal(gate.take(), effort)
    assert gate.take() is None  # nothing new: the rig holds the effort in force
    assert gate.counts == dict(received=1, applied=1, rejected=0, watchdog_trips=0)


def test_only_the_newest_command_of_a_tick_is_applied():
    gate = make_gate()
    for k in range(5):
        gate.offer([float(k) / 10], 0, now=1.0)
    np.testing.assert_array_equal(gate.take(), [0.4])
    assert gate.counts['applied'] == 1 and gate.counts['received'] == 5


@pytest.mark.parametrize('effort,applied', [
    ([2.9], [2.9]),
    ([3.0], [3.0]),
    ([1e12], [3.0]),
    ([-1e12], [-3.0]),
    ([-7.0, 0.5], [-3.0, 0.5]),
])
def test_effort_saturates_at_max_effort(effort, applied):
    """Each actuated joint is clipped to ``[-max_effort, max_effort]`` on its own.

    Parameters
    ----------
    effort : list of float
        The command.
    applied : list of float
        What the tick applies (``max_effort`` is 3 N m).
    """
    gate = make_gate(n_inputs=len(effort))
    gate.offer(effort, 0, now=1.0)
    np.testing.assert_array_equal(gate.take(), applied)


def test_saturation_follows_a_changed_max_effort():
    """``max_effort`` is a runtime parameter: the tick applies the value in force then."""
    gate = make_gate()
    gate.offer([10.0], 0, now=1.0)
    gate.max_effort = 5.0
    np.testing.assert_array_equal(gate.take(), [5.0])


@pytest.mark.parametrize('state_ns,answers_ns,accepted', [
    (3_000_000, 3_000_000, True),    # answers the state just published
    (3_000_000, 1_500_000, False),   # answers an older one
    (3_000_000, 0, False),           # names none
])
def test_lockstep_accepts_only_an_answer_to_the_state_just_published(state_ns, answers_ns,
                                                                     accepted):
    """With ``answer_current_state`` a command must name the last published state's stamp.

    Parameters
    ----------
    state_ns : int
        Stamp of the state just published [ns].
    answers_ns : int
        Stamp the command answers [ns].
    accepted : bool
        Expected outcome.
    """
    gate = make_gate(answer_current_state=True)
    gate.state_published(state_ns)
    verdict = gate.offer([1.0], answers_ns, now=1.0)
    assert verdict.accepted is accepted
    assert verdict.rejected == ('' if accepted else STALE_STATE)


def test_realtime_accepts_an_answer_to_an_older_state():
    gate = make_gate()
    gate.state_published(3_000_000)
    assert gate.offer([1.0], 1_500_000, now=1.0).accepted


# -- the watchdog ---------------------------------------------------------------------------
def test_the_watchdog_is_not_armed_before_the_first_accepted_command():
    gate = make_gate()
    gate.offer([math.nan], 0, now=0.0)  # rejected: does not arm
    assert not gate.check_watchdog(now=1e6)
    assert not gate.fault and gate.counts['watchdog_trips'] == 0


@pytest.mark.parametrize('silence,trips', [
    (TIMEOUT / 2, False),
    (TIMEOUT, False),         # exactly the timeout: not yet stale
    (TIMEOUT * 1.001, True),
    (10.0, True),
])
def test_the_watchdog_trips_after_the_timeout_of_silence(silence, trips):
    """Stale once more than ``watchdog_timeout`` passed since the last accepted command.

    Parameters
    ----------
    silence : float
        Steady-clock time since that command [s].
    trips : bool
        Whether the watchdog trips.
    """
    gate = make_gate()
    gate.offer([1.0], 0, now=0.0)  # from 0: the silence is exact in floating point
    assert gate.check_watchdog(now=silence) is trips
    assert gate.fault is trips and gate.counts['watchdog_trips'] == int(trips)


def test_a_trip_latches_a_fault_with_its_reason_and_zero_effort_until_reset():
    """Tripped: the reason names the silence, nothing more is applied, the trip counts once."""
    gate = make_gate()
    gate.offer([1.0], 0, now=10.0)
    gate.offer([2.0], 0, now=10.005)  # fed: the silence runs from here
    gate.take()
    gate.offer([2.5], 0, now=10.006)  # accepted before the trip, but never applied
    assert gate.check_watchdog(now=10.5)
    assert gate.fault and gate.fault_reason.startswith('watchdog: no command for 0.49')
    assert gate.take() is None
    assert not gate.check_watchdog(now=20.0)  # latched: it does not trip again
    assert gate.counts['watchdog_trips'] == 1
    verdict = gate.offer([1.0], 0, now=20.0)
    assert not verdict.accepted and verdict.rejected == ''  # well-formed, but latched
    assert gate.take() is None and gate.counts['applied'] == 1


def test_commands_keep_the_watchdog_fed():
    gate = make_gate()
    for k in range(100):
        now = k * TIMEOUT * 0.9
        gate.offer([1.0], 0, now=now)
        assert not gate.check_watchdog(now=now + TIMEOUT * 0.9)


def test_a_watchdog_timed_by_the_caller_trips_and_counts():
    """Lockstep times its own wait for an answer: :meth:`trip` counts and latches."""
    gate = make_gate()
    assert gate.trip('lockstep: no command answering the state within 5.000 s')
    assert gate.fault and gate.fault_reason.startswith('lockstep:')
    assert gate.counts['watchdog_trips'] == 1


def test_another_fault_latches_without_counting_a_trip():
    gate = make_gate()
    assert gate.latch_fault('2 publishers on /joint_commands')
    assert not gate.latch_fault('lifecycle error')  # already latched: not new
    assert gate.fault_reason == 'lifecycle error'
    assert gate.counts['watchdog_trips'] == 0


# -- e-stop and reset -----------------------------------------------------------------------
def test_the_estop_latches_and_drops_the_waiting_command():
    gate = make_gate()
    gate.offer([1.0], 0, now=1.0)
    gate.latch_estop()
    assert gate.estop and gate.latched and not gate.fault
    assert gate.take() is None
    assert not gate.offer([1.0], 0, now=1.1).accepted
    assert gate.take() is None and gate.counts['applied'] == 0


@pytest.mark.parametrize('latch', ['fault', 'estop', 'both'])
def test_reset_clears_the_latches_and_disarms_the_watchdog(latch):
    """After :meth:`reset` commands are applied again, and the watchdog waits to be re-armed.

    Parameters
    ----------
    latch : str
        What was latched before the reset.
    """
    gate = make_gate()
    gate.offer([1.0], 0, now=1.0)
    if latch in ('fault', 'both'):
        gate.check_watchdog(now=2.0)
    if latch in ('estop', 'both'):
        gate.latch_estop()
    gate.reset()
    assert not (gate.fault or gate.estop or gate.armed) and gate.fault_reason == ''
    assert not gate.check_watchdog(now=100.0)
    assert gate.offer([1.0], 0, now=100.0).accepted
    np.testing.assert_array_equal(gate.take(), [1.0])


@pytest.mark.parametrize('answers_ns,accepted', [
    (1_500_000, False),   # a state from before the reset (in flight)
    (3_000_000, False),   # the last state published before the reset
    (4_500_000, True),    # a state published after it
    (0, True),            # names no state
])
def test_a_command_answering_a_state_from_before_the_reset_is_rejected(answers_ns, accepted):
    """A command computed before the reset must not re-arm the watchdog.

    Parameters
    ----------
    answers_ns : int
        Stamp the command answers [ns]; the reset came after the state stamped 3 ms.
    accepted : bool
        Expected outcome.
    """
    gate = make_gate()
    gate.state_published(3_000_000)
    gate.reset()
    gate.state_published(4_500_000)
    verdict = gate.offer([1.0], answers_ns, now=1.0)
    assert verdict.accepted is accepted and gate.armed is accepted
    assert verdict.rejected == ('' if accepted else BEFORE_RESET)
