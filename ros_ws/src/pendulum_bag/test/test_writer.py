"""BagWriter: rosbag2 records, timestamp validation, flushing, splitting."""

from bagutil import JOINT_STATE, T0, joint_state, joint_state_encoder, write_joint_states
from mcap.reader import make_reader
from pendulum_bag.core.qos import INFINITE_NS, merge_offered, profiles_from_yaml, profiles_to_yaml
from pendulum_bag.core.writer import LOSS_METADATA, BagWriter
import pytest
import yaml


def test_records_have_the_rosbag2_form(tmp_path):
    path = tmp_path / 'a.mcap'
    write_joint_states(path, 10)
    with open(path, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        (schema,) = summary.schemas.values()
        (channel,) = summary.channels.values()
        assert (schema.name, schema.encoding) == (JOINT_STATE, 'ros2msg')
        assert channel.schema_id == schema.id != 0
        assert channel.message_encoding == 'cdr'
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert qos[0]['history'] == 'keep_last'
        assert qos[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        messages = list(reader.iter_messages())
    assert [m.log_time for _, _, m in messages] == [T0 + i * 1_000_000 for i in range(10)]
    assert all(m.publish_time == m.log_time - 1000 and m.sequence == 0 for _, _, m in messages)


@pytest.mark.parametrize('log_time, publish_time', [
    (-1, None), (1.5, None), ('12', None), (None, None), (True, None), (2**64, None),
    (T0, -5), (T0, 3.0),
])
def test_bad_timestamps_are_rejected_and_leave_the_writer_consistent(tmp_path, log_time,
                                                                     publish_time):
    path = tmp_path / 'v.mcap'
    data = joint_state_encoder()(joint_state(0))
    writer = BagWriter(path)
    writer.add_topic('/js', JOINT_STATE)
    writer.write('/js', data, T0)
    with pytest.raises(ValueError):
        writer.write('/js', data, log_time, publish_time)
    writer.write('/js', data, T0 + 1)
    writer.close()
    assert (writer.received, writer.written, writer.rejected) == (3, 2, 1)
    with open(path, 'rb') as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        assert stats.message_count == 2
        assert (stats.message_start_time, stats.message_end_time) == (T0, T0 + 1)
        assert len(list(reader.iter_messages())) == 2


@pytest.mark.parametrize('call', [
    lambda w: w.write('/unknown', b'x', T0),
    lambda w: w.write('/js', 'not bytes', T0),
    lambda w: w.add_topic('relative', JOINT_STATE),
    lambda w: w.add_topic('/js', 'std_msgs/msg/String'),
])
def test_misuse_raises_value_error(tmp_path, call):
    writer = BagWriter(tmp_path / 'm.mcap')
    writer.add_topic('/js', JOINT_STATE)
    with pytest.raises(ValueError):
        call(writer)
    writer.close()


def test_flush_interval_puts_data_on_disk_before_close(tmp_path):
    path = tmp_path / 'f.mcap'
    writer = BagWriter(path, flush_interval_s=0.0)
    writer.add_topic('/js', JOINT_STATE)
    size_before = path.stat().st_size
    writer.write('/js', joint_state_encoder()(joint_state(0)), T0)
    assert path.stat().st_size > size_before  # a finished chunk reached the OS
    writer.close()


def test_refuses_to_overwrite(tmp_path):
    path = tmp_path / 'o.mcap'
    path.write_bytes(b'precious')
    with pytest.raises(FileExistsError):
        BagWriter(path)
    assert path.read_bytes() == b'precious'


@pytest.mark.parametrize('kwargs', [
    {'split_size': 20_000, 'chunk_size': 4096},
    {'split_duration': 0.25},
])
def test_split_files_are_each_valid(tmp_path, kwargs):
    writer = write_joint_states(tmp_path / 'run.mcap', 1000, **kwargs)
    assert len(writer.paths) > 1
    assert [p.name for p in writer.paths] == [f'run_{i}.mcap' for i in range(len(writer.paths))]
    total = 0
    for p in writer.paths:
        with open(p, 'rb') as f:
            reader = make_reader(f)
            assert len(reader.get_summary().schemas) == 1
            total += len(list(reader.iter_messages()))
    assert total == 1000


@pytest.mark.parametrize('compression', ['zstd', 'none', 'lz4'])
def test_compressions(tmp_path, compression):
    path = tmp_path / 'c.mcap'
    write_joint_states(path, 50, compression=compression)
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    expected = '' if compression == 'none' else compression
    assert {c.compression for c in summary.chunk_indexes} == {expected}


@pytest.mark.parametrize('profile', [
    {'history': 'keep_last', 'depth': 7, 'reliability': 'best_effort'},
    {'history': 'unknown', 'depth': 0, 'durability': 'transient_local', 'deadline': 5_000_000},
    {'liveliness': 'manual_by_topic', 'lifespan': INFINITE_NS},
])
def test_qos_yaml_round_trip(profile):
    (back,) = profiles_from_yaml(profiles_to_yaml([profile]))
    for key, value in profile.items():
        assert back[key] == value


@pytest.mark.parametrize('offers, reliability, durability', [
    ([], 'reliable', 'volatile'),
    ([{'reliability': 'reliable'}, {'reliability': 'best_effort'}], 'best_effort', 'volatile'),
    ([{'durability': 'transient_local'}] * 2, 'reliable', 'transient_local'),
    ([{'durability': 'transient_local'}, {}], 'reliable', 'volatile'),
])
def test_subscription_qos_is_compatible_with_all_offers(offers, reliability, durability):
    merged = merge_offered(offers, depth=100)
    assert (merged['reliability'], merged['durability'], merged['depth']) == (
        reliability, durability, 100)


def test_depth_zero_asks_for_keep_all():
    merged = merge_offered([{'history': 'keep_last', 'depth': 1000}], depth=0)
    assert merged['history'] == 'keep_all'
    with pytest.raises(ValueError, match='depth'):
        merge_offered([], depth=-1)


def test_losses_are_counted_per_topic_and_stored_in_every_split_file(tmp_path):
    encode = joint_state_encoder()
    writer = BagWriter(tmp_path / 'run.mcap', split_duration=0.5)
    writer.add_topic('/js', JOINT_STATE)
    writer.add_topic('/quiet', JOINT_STATE)
    for i in range(100):
        writer.write('/js', encode(joint_state(i)), T0 + i * 10_000_000)
        if i in (10, 70):
            writer.note_lost('/js', 3)
    writer.close()
    assert writer.counts()['lost'] == {'/js': 6, '/quiet': 0}
    per_file = []
    for path in writer.paths:
        with open(path, 'rb') as f:
            (record,) = [m for m in make_reader(f).iter_metadata()
                         if m.name == LOSS_METADATA]
        per_file.append({k: int(v) for k, v in record.metadata.items()})
    assert per_file == [{'/js': 3, '/quiet': 0}, {'/js': 3, '/quiet': 0}]


@pytest.mark.parametrize('topic, count', [('/unknown', 1), ('/js', -1)])
def test_note_lost_misuse_raises_value_error(tmp_path, topic, count):
    writer = BagWriter(tmp_path / 'x.mcap')
    writer.add_topic('/js', JOINT_STATE)
    with pytest.raises(ValueError):
        writer.note_lost(topic, count)
    writer.close()
