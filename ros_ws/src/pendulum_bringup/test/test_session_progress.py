"""ExperimentSession.progress: the line is redrawn at a bounded rate, not every callback."""

from pendulum_bringup import session as session_mod
from pendulum_bringup.session import ExperimentSession
import pytest


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def clocked(monkeypatch, tmp_path, capsys):
    clock = FakeClock()
    monkeypatch.setattr(session_mod.time, 'monotonic', clock)
    s = ExperimentSession('golf', [], tmp_path / 'p.yaml', log_dir=tmp_path,
                          progress_interval=0.1)
    return s, clock, capsys


def test_the_line_is_drawn_once_per_interval(clocked):
    s, clock, capsys = clocked
    built = []

    def line():
        built.append(1)
        return f'line {len(built)}'
    for _ in range(50):          # fifty callbacks within one interval
        s.progress(line)
    clock.now += 0.1
    s.progress(line)
    assert len(built) == 2       # the text is not even built in between
    assert capsys.readouterr().err.count('\r') == 2


@pytest.mark.parametrize(('text', 'drawn'), [('done', 2), (lambda: 'done', 2)])
def test_force_draws_at_once(clocked, text, drawn):
    s, _, capsys = clocked
    s.progress('first')
    s.progress(text, force=True)
    err = capsys.readouterr().err
    assert err.count('\r') == drawn and err.rstrip().endswith('done')


def test_quiet_draws_nothing(monkeypatch, tmp_path, capsys):
    s = ExperimentSession('golf', [], tmp_path / 'p.yaml', log_dir=tmp_path, quiet=True)
    s.progress(lambda: pytest.fail('built while quiet'), force=True)
    assert capsys.readouterr().err == ''
