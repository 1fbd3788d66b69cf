"""info, export, plot and the bag CLI, including damaged files and hostile topic names."""

import csv

from bagutil import T0, joint_state, joint_state_encoder, write_joint_states
from mcap.writer import Writer
from pendulum_bag.cli import main
from pendulum_bag.core.errors import BagError
from pendulum_bag.core.export import export_csv
from pendulum_bag.core.info import bag_info
from pendulum_bag.core.paths import confined_path, topic_file_name
from pendulum_bag.core.plot import plot_joint_states
from pendulum_bag.core.schema import schema_text
from pendulum_bag.core.writer import BagWriter
import pytest


@pytest.fixture()
def bag(tmp_path):
    path = tmp_path / 'run.mcap'
    write_joint_states(path, 201, period_ns=5_000_000, chunk_size=2048)  # 200 Hz, 1 s
    return path


def test_info_counts_rates_duration(bag):
    info = bag_info(bag)
    assert info.profile == 'ros2' and info.message_count == 201
    assert info.start_ns == T0 and info.end_ns == T0 + 200 * 5_000_000
    assert info.duration_s == pytest.approx(1.0)
    t = info.topics['/joint_states']
    assert (t.type_name, t.count) == ('sensor_msgs/msg/JointState', 201)
    assert t.rate_hz == pytest.approx(200.0)
    assert t.lost == 0 and info.lost == 0


def test_info_shows_losses_and_unknown_counts(tmp_path, capsys):
    counted = tmp_path / 'counted.mcap'
    writer = BagWriter(counted)
    writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    writer.write('/joint_states', joint_state_encoder()(joint_state(0)), T0)
    writer.note_lost('/joint_states', 4)
    writer.close()
    assert bag_info(counted).topics['/joint_states'].lost == 4
    assert main(['info', str(counted)]) == 0
    out = capsys.readouterr().out
    assert 'Lost:              4' in out and 'lost: 4' in out
    # A file from another tool (no loss record): not counted, which is not zero.
    other = tmp_path / 'other.mcap'
    with open(other, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2')
        schema = w.register_schema('std_msgs/msg/String', 'ros2msg', b'string data')
        channel = w.register_channel('/chatter', 'cdr', schema)
        w.add_message(channel, log_time=T0, data=b'\x00\x01\x00\x00\x01\x00\x00\x00\x00',
                      publish_time=T0)
        w.finish()
    info = bag_info(other)
    assert info.topics['/chatter'].lost is None and info.lost is None
    assert main(['info', str(other)]) == 0
    assert 'lost: ?' in capsys.readouterr().out


def test_export_writes_flattened_rows(bag, tmp_path):
    out = tmp_path / 'csv'
    result = export_csv(bag, out)
    path, rows = result['/joint_states']
    assert path == (out / 'joint_states.csv').resolve() and rows == 201
    with open(path, newline='') as f:
        table = list(csv.DictReader(f))
    assert len(table) == 201
    row = table[7]
    expected = joint_state(7)
    assert int(row['log_time_ns']) == T0 + 7 * 5_000_000
    assert float(row['time_s']) == pytest.approx(0.035)
    assert row['name.0'] == 'theta' and row['header.frame_id'] == 'base'
    assert float(row['position.1']) == expected['position'][1]
    assert float(row['velocity.0']) == expected['velocity'][0]
    assert int(row['header.stamp.nanosec']) == expected['header']['stamp']['nanosec']


def test_export_unknown_topic_is_an_error(bag, tmp_path):
    with pytest.raises(BagError, match='/nope'):
        export_csv(bag, tmp_path / 'csv', topics=['/nope'])


def test_plot_writes_png(bag, tmp_path):
    (png,) = plot_joint_states(bag, tmp_path / 'plots')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('topic', [
    '/../../etc/evil', '/a/../b', '/a\\b', 'relative', '/a/./b', '/a b', '/a/\0', '//', '/',
])
def test_topic_names_that_could_escape_are_refused(topic):
    with pytest.raises(BagError, match='refusing topic name'):
        topic_file_name(topic, '.csv')


@pytest.mark.parametrize('topic, name', [('/joint_states', 'joint_states.csv'),
                                         ('/ns/a_1/b', 'ns__a_1__b.csv')])
def test_topic_file_names(topic, name):
    assert topic_file_name(topic, '.csv') == name


@pytest.mark.parametrize('name', ['../x.csv', '/tmp/x.csv', 'sub/x.csv'])
def test_confined_path_refuses_outside(tmp_path, name):
    with pytest.raises(BagError):
        confined_path(tmp_path, name)


def test_export_of_a_bag_with_hostile_topic_writes_nothing_outside(tmp_path):
    # A file written by someone else, with a topic name no ROS graph would allow.
    path = tmp_path / 'hostile.mcap'
    with open(path, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2')
        sid = w.register_schema('sensor_msgs/msg/JointState', 'ros2msg',
                                schema_text('sensor_msgs/msg/JointState').encode())
        cid = w.register_channel('/../../escaped', 'cdr', sid)
        w.add_message(cid, T0, joint_state_encoder()(joint_state(0)), T0)
        w.finish()
    out = tmp_path / 'deep' / 'out'
    assert main(['export', str(path), '--out', str(out)]) == 1
    assert not (tmp_path / 'escaped.csv').exists()
    assert not list(tmp_path.rglob('*.csv'))


def _damaged(tmp_path, kind, good):
    path = tmp_path / f'{kind}.mcap'
    data = good.read_bytes()
    content = {
        'empty': b'',
        'text': b'hello, world\n',
        'truncated': data[: len(data) // 2],
        'garbage_after_magic': data[:8] + bytes(range(256)) * 4,
        'flipped_chunk': data[:60] + bytes(b ^ 0xFF for b in data[60:200]) + data[200:],
    }[kind]
    path.write_bytes(content)
    return path


@pytest.mark.parametrize('command', ['info', 'export', 'plot'])
@pytest.mark.parametrize('kind', ['empty', 'text', 'truncated', 'garbage_after_magic',
                                  'flipped_chunk'])
def test_damaged_files_give_one_line_errors(tmp_path, bag, capsys, command, kind):
    path = _damaged(tmp_path, kind, bag)
    argv = [command, str(path)] + ([] if command == 'info' else ['--out', str(tmp_path / 'o')])
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith(f'bag: error: {path}: ') and err.count('\n') == 1
    assert 'Traceback' not in err


@pytest.mark.parametrize('target, message', [('missing.mcap', 'no such file'),
                                             ('.', 'is a directory')])
def test_missing_or_directory(tmp_path, capsys, target, message):
    assert main(['info', str(tmp_path / target)]) == 1
    assert message in capsys.readouterr().err


def test_not_mcap_message(tmp_path, capsys):
    path = tmp_path / 'x.mcap'
    path.write_text('plain text')
    assert main(['salvage', str(path), '--out', str(tmp_path / 'y.mcap')]) == 1
    assert capsys.readouterr().err == f'bag: error: {path}: not an MCAP file\n'


def test_cli_salvage_then_info(tmp_path, bag, capsys):
    damaged = _damaged(tmp_path, 'truncated', bag)
    fixed = tmp_path / 'fixed.mcap'
    assert main(['salvage', str(damaged), '--out', str(fixed)]) == 0
    assert 'recovered' in capsys.readouterr().out
    assert main(['info', str(fixed)]) == 0
    assert 'sensor_msgs/msg/JointState' in capsys.readouterr().out
