"""The experiment session's decisions, without ROS: node commands, readiness, phases, summary."""

import json

from pendulum_bringup.core.session import (
    COMPOSED_STACK,
    Deadline,
    NodeSpec,
    composition,
    finite_or,
    first_entries,
    phase_changes,
    phase_durations,
    progress_text,
    recorder_missing,
    recorder_spec,
    write_summary,
)
import pytest


def test_node_arguments_put_the_parameter_file_first_and_fill_in_the_clock():
    plant = NodeSpec('plant', 'pendulum_sim', 'plant', ('-p', 'clock_mode:={clock}'))
    assert plant.arguments('/cfg/golf.yaml', 'lockstep') == [
        '--params-file', '/cfg/golf.yaml', '-p', 'clock_mode:=lockstep']
    later = plant.with_args('-p', 'watchdog_timeout:=0.25')
    assert later.arguments('g.yaml', 'realtime')[-2:] == ['-p', 'watchdog_timeout:=0.25']
    assert plant.ros_args == ('-p', 'clock_mode:={clock}')   # unchanged
    name, package, executable, extra = plant                  # unpacks like a tuple
    assert (name, package, executable) == ('plant', 'pendulum_sim', 'plant')
    rec = recorder_spec('/tmp/x.mcap')
    assert (rec.name, rec.package, rec.executable) == ('recorder', 'pendulum_bag', 'recorder')
    assert rec.arguments('p.yaml', 'realtime')[-1] == 'output:=/tmp/x.mcap'


def test_the_recorder_is_ready_once_its_status_confirms_every_topic():
    topics = ['/joint_states', '/controller/status']
    assert recorder_missing(None, topics) == ['a /recorder/status message']
    status = {'matched': {'/joint_states': 1}, 'written_by_topic': {'/joint_states': 0}}
    assert recorder_missing(status, topics, ['/joint_states']) == [
        '/controller/status matched', '/joint_states written']
    status = {'matched': {'/joint_states': 1, '/controller/status': 2},
              'written_by_topic': {'/joint_states': 3}}
    assert recorder_missing(status, topics, ['/joint_states']) == []
    assert recorder_missing({'matched': {'/joint_states': 0}}, ['/joint_states']) == [
        '/joint_states matched']


def test_phases_entries_and_durations():
    stamps = [10.0, 10.5, 11.0, 12.0, 12.5, 13.0]
    phases = ['swing_up', 'swing_up', 'stabilize_UD', 'swing_up', 'swing_up', 'stabilize_UD']
    changes = phase_changes(stamps, phases)
    assert changes == [(10.0, 'swing_up'), (11.0, 'stabilize_UD'), (12.0, 'swing_up'),
                       (13.0, 'stabilize_UD')]
    assert phase_durations(changes, 14.0) == {'swing_up': 2.0, 'stabilize_UD': 2.0}
    assert phase_durations([], 3.0) == {}
    assert first_entries(stamps, phases) == {'swing_up': 0.0, 'stabilize_UD': 1.0}
    assert first_entries([], []) == {}
    assert first_entries([1.0, 1.00001234], ['a', 'b']) == {'a': 0.0, 'b': 0.0}


def test_deadline_counts_wall_time_from_its_start():
    now = [100.0]
    deadline = Deadline(5.0, clock=lambda: now[0])
    assert not deadline.expired() and deadline.remaining() == 5.0
    now[0] = 105.5
    assert deadline.expired() and deadline.remaining() == -0.5


def test_summary_file_and_progress_line(tmp_path):
    path = write_summary(tmp_path / 'deep' / 's.json', {'success': True, 'x': [1, 2]})
    assert json.loads(path.read_text()) == {'success': True, 'x': [1, 2]}
    assert path.read_text().endswith('\n')
    line = progress_text('golf t=1.0', width=20)
    assert line == '\rgolf t=1.0          ' and len(progress_text('x' * 300)) == 101
    assert finite_or(float('nan')) == 0.0 and finite_or(2.5) == 2.5


def test_composition_comes_from_the_flag_then_the_file():
    file = {'plant': {'ros__parameters': {'composition': 'composed'}}}
    assert composition({}, False) == 'distributed'
    assert composition(file, False) == 'composed'
    assert composition({}, True) == 'composed'
    with pytest.raises(ValueError, match='plant.composition must be one of'):
        composition({'plant': {'ros__parameters': {'composition': 'fused'}}}, False)
    with pytest.raises(ValueError, match='cannot run composed: a camera'):
        composition(file, False, cannot_compose='a camera')
    assert composition({}, False, cannot_compose='a camera') == 'distributed'


def test_the_composed_stack_is_one_process_with_the_clock():
    (stack,) = COMPOSED_STACK
    assert (stack.package, stack.executable) == ('pendulum_bringup', 'stack')
    assert stack.arguments('g.yaml', 'lockstep')[-1] == 'clock_mode:=lockstep'
