"""node_main's executor choice: PENDULUM_EXECUTOR, the EventsExecutor and its fallbacks."""

import sys

from pendulum_common import node_main
from pendulum_common.node_main import executor_kind, make_executor, run_node
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


@pytest.mark.parametrize(('value', 'kind'), [
    (None, node_main.DEFAULT_EXECUTOR), ('', node_main.DEFAULT_EXECUTOR),
    ('events', 'events'), (' Single ', 'single'),
])
def test_the_environment_names_the_executor(value, kind):
    env = {} if value is None else {node_main.EXECUTOR_ENV: value}
    assert executor_kind(env) == kind


def test_an_unknown_executor_is_an_error():
    with pytest.raises(ValueError, match='PENDULUM_EXECUTOR=.multi.: expected one of'):
        executor_kind({node_main.EXECUTOR_ENV: 'multi'})


def test_events_when_asked_for(context, capfd):
    # capfd, not capsys: the EventsExecutor enables faulthandler, which needs a real stderr.
    executor, kind = make_executor('events', context=context)
    executor.shutdown()
    assert kind == 'events' and not isinstance(executor, SingleThreadedExecutor)
    assert capfd.readouterr().err == ''


def test_single_without_a_word(context, capsys):
    executor, kind = make_executor('single', context=context)
    assert kind == 'single' and isinstance(executor, SingleThreadedExecutor)
    assert capsys.readouterr().err == ''


def test_a_missing_events_executor_falls_back_with_one_warning(context, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, 'rclpy.experimental', None)   # the import then fails
    executor, kind = make_executor('events', context=context, program='recorder')
    assert kind == 'single' and isinstance(executor, SingleThreadedExecutor)
    assert capsys.readouterr().err == (
        'recorder: warning: this rclpy has no rclpy.experimental.EventsExecutor; '
        'using the SingleThreadedExecutor\n')


def test_a_refused_events_executor_falls_back(context, capsys, monkeypatch):
    import rclpy.experimental

    def refuse(**_kwargs):
        raise RuntimeError('no events here\nsecond line')
    monkeypatch.setattr(rclpy.experimental, 'EventsExecutor', refuse)
    _, kind = make_executor('events', context=context, program='controller')
    assert kind == 'single'
    assert capsys.readouterr().err == (
        'controller: warning: the EventsExecutor was refused: no events here; '
        'using the SingleThreadedExecutor\n')


def test_a_node_that_refuses_events_keeps_the_ordinary_executor(context, capsys):
    _, kind = make_executor('events', context=context, program='plant',
                            events_refused='its loop takes commands past the executor')
    assert kind == 'single'
    assert capsys.readouterr().err == (
        'plant: warning: its loop takes commands past the executor; '
        'using the SingleThreadedExecutor\n')


def test_run_node_rejects_an_unknown_executor_in_one_line(capsys, monkeypatch):
    monkeypatch.setenv(node_main.EXECUTOR_ENV, 'bogus')
    made = []
    assert run_node('recorder', lambda: made.append(1), ['recorder']) == 2
    assert not made
    assert capsys.readouterr().err.startswith("recorder: error: PENDULUM_EXECUTOR='bogus'")
