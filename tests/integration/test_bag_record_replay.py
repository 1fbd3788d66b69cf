"""Record and replay through DDS: the recorder, the player, and a recorder killed mid-run.

Nodes run in-process on the private context of ``ros_env`` (tests/conftest.py); the SIGKILL
and signal tests run the recorder as a subprocess, as it runs in the stack.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap.writer import Writer
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

REPO = Path(__file__).resolve().parents[2]
BAG_SRC = REPO / 'ros_ws' / 'src' / 'pendulum_bag'
if str(BAG_SRC) not in sys.path:  # the source tree, when the workspace is not sourced
    sys.path.insert(0, str(BAG_SRC))

from pendulum_bag.core.errors import BagError  # noqa: E402
from pendulum_bag.core.info import bag_info  # noqa: E402
from pendulum_bag.core.reader import BagReader  # noqa: E402
from pendulum_bag.core.salvage import salvage  # noqa: E402
from pendulum_bag.core.schema import schema_text  # noqa: E402
from pendulum_bag.core.writer import BagWriter  # noqa: E402
from pendulum_bag.player_node import Player, PlayerError  # noqa: E402
from pendulum_bag.recorder_node import Recorder  # noqa: E402
from pendulum_bag.ros_types import decode  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

pytestmark = pytest.mark.integration
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def joint_state(i, stamp_ns=None):
    msg = JointState()
    stamp_ns = 1_000_000_000 + i * 1_500_000 if stamp_ns is None else stamp_ns
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = 'base'
    msg.name = ['theta', 'phi']
    msg.position = [0.01 * i, -0.02 * i]
    msg.velocity = [float(i), 1.0 / (i + 1)]
    msg.effort = [0.5]
    return msg


def test_recorded_stream_decodes_to_what_was_published(ros_env, tmp_path):
    n = 400
    talker = ros_env.node('talker')
    pub = talker.create_publisher(JointState, 'joint_states', RELIABLE)
    rec_node = ros_env.node('recorder')
    recorder = Recorder(rec_node, tmp_path / 'rec.mcap', topics=['/joint_states'],
                        discovery_period_s=0.1)
    try:
        ros_env.spin_until(lambda: '/joint_states' in recorder.subscribed
                           and pub.get_subscription_count() > 0, 30.0, 'recorder subscribed')
        sent = [joint_state(i) for i in range(n)]
        queue = list(sent)

        def tick():
            if queue:
                pub.publish(queue.pop(0))

        talker.create_timer(0.0015, tick)
        ros_env.spin_until(lambda: recorder.writer.written == n, 60.0, 'all messages written')
    finally:
        counts = recorder.close()
    assert counts['received'] == counts['written'] == n
    messages = list(BagReader(tmp_path / 'rec.mcap').messages())
    assert [decode(m.type_name, m.data) for m in messages] == sent
    log_times = [m.log_time_ns for m in messages]
    assert log_times == sorted(log_times)
    assert all(m.publish_time_ns <= m.log_time_ns for m in messages)
    with open(tmp_path / 'rec.mcap', 'rb') as f:
        (channel,) = make_reader(f).get_summary().channels.values()
    assert 'reliability: reliable' in channel.metadata['offered_qos_profiles']
    assert channel.metadata['topic_type_hash'].startswith('RIHS01_')


def test_topics_appearing_later_are_discovered_and_status_is_published(ros_env, tmp_path):
    rec_node = ros_env.node('recorder')
    recorder = Recorder(rec_node, tmp_path / 'late.mcap', topic_regex='^/late_',
                        discovery_period_s=0.1, status_period_s=0.1)
    listener = ros_env.node('status_listener')
    statuses = []
    listener.create_subscription(String, '/recorder/status',
                                 lambda m: statuses.append(json.loads(m.data)), 10)
    try:
        ros_env.spin_until(lambda: statuses, 30.0, 'a status message')
        assert recorder.subscribed == {}
        talker = ros_env.node('late_talker')
        pub = talker.create_publisher(String, 'late_topic', RELIABLE)
        other = talker.create_publisher(String, 'ignored_topic', RELIABLE)
        ros_env.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'late discovery')
        for i in range(5):
            pub.publish(String(data=f'm{i}'))
            other.publish(String(data='not recorded'))
        ros_env.spin_until(lambda: statuses[-1]['written'] == 5, 30.0, 'status shows 5')
    finally:
        recorder.close()
    assert recorder.subscribed == {'/late_topic': 'std_msgs/msg/String'}
    assert [decode(m.type_name, m.data).data
            for m in BagReader(tmp_path / 'late.mcap').messages()] == [f'm{i}' for i in range(5)]


def _synthetic_bag(path, gaps_ms):
    """A bag of JointState messages whose log times are spaced by ``gaps_ms``."""
    writer = BagWriter(path)
    writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState',
                     offered_qos=[{'history': 'unknown', 'depth': 0}])
    t = 1_700_000_000_000_000_000
    times = []
    for i, gap in enumerate([0] + list(gaps_ms)):
        t += int(gap * 1e6)
        times.append(t)
        writer.write('/joint_states', serialize_message(joint_state(i, t)), t)
    writer.close()
    return times


GAPS_MS = [5, 10, 20, 5, 40, 10] * 6  # 36 gaps, 3.6 s of bag time


@pytest.mark.parametrize('rate', [1.0, 2.0])
def test_replay_keeps_order_and_content(ros_env, tmp_path, rate):
    times = _synthetic_bag(tmp_path / 'play.mcap', GAPS_MS)
    listener = ros_env.node('listener')
    arrivals = []
    listener.create_subscription(JointState, 'joint_states', arrivals.append, RELIABLE)
    player = Player(ros_env.node('player'), tmp_path / 'play.mcap', rate=rate)
    try:
        ros_env.spin_until(
            lambda: player.publishers['/joint_states'].get_subscription_count() > 0,
            30.0, 'player matched')
        player.start()
        ros_env.spin_until(lambda: len(arrivals) == len(times), 60.0, 'all replayed')
        assert player.wait(10.0) and player.error is None
    finally:
        player.close()
    stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in arrivals]
    assert stamps == times  # same messages, same order


class FakeTime:
    """A clock for the player: a wait advances it by the time waited, a reading by 10 us (the
    cost of the player's final spin to a deadline)."""

    def __init__(self):
        self.now_ns = 1_000_000_000

    def perf_counter_ns(self):
        self.now_ns += 10_000
        return self.now_ns

    def wait(self, seconds):
        self.now_ns += int(round(seconds * 1e9))
        return False

    def is_set(self):
        return False


class RecordingPublisher:
    def __init__(self, clock):
        self.clock, self.at = clock, []

    def publish(self, data):
        self.at.append(self.clock.now_ns)


@pytest.mark.parametrize('rate', [0.5, 1.0, 2.0])
def test_replay_schedule_follows_the_log_times_at_the_rate(ros_env, tmp_path, monkeypatch,
                                                          rate):
    """Each message is published at its log time from the start, divided by the rate, measured
    on the player's clock (a fake one: the schedule, not the machine's load, is under test)."""
    import pendulum_bag.player_node as player_node
    times = _synthetic_bag(tmp_path / 'play.mcap', GAPS_MS)
    clock = FakeTime()
    monkeypatch.setattr(player_node, 'time', clock)
    player = Player(ros_env.node('player'), tmp_path / 'play.mcap', rate=rate)
    publisher = RecordingPublisher(clock)
    player.publishers = {'/joint_states': publisher}
    player._stop = clock
    player._play_once()
    start = publisher.at[0]
    offsets = [t - start for t in publisher.at]
    expected = [(t - times[0]) / rate for t in times]
    # A wait ends _SPIN_NS before the deadline and the player spins the rest: no publication is
    # early, none later than a spin step (plus the readings around it) after its deadline.
    assert len(offsets) == len(expected)
    assert all(-10_000 <= o - e <= 30_000 for o, e in zip(offsets, expected, strict=True))


def test_start_offset_clock_and_loop(ros_env, tmp_path):
    times = _synthetic_bag(tmp_path / 'play.mcap', [10] * 50)  # 0.5 s
    listener = ros_env.node('listener')
    got, clocks = [], []
    listener.create_subscription(JointState, 'joint_states', got.append, RELIABLE)
    listener.create_subscription(Clock, '/clock', clocks.append,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    player = Player(ros_env.node('player'), tmp_path / 'play.mcap', rate=1.0,
                    start_offset=0.25, loop=True, clock=True, clock_frequency=100.0)
    try:
        ros_env.spin_until(
            lambda: player.publishers['/joint_states'].get_subscription_count() > 0,
            30.0, 'player matched')
        player.start()
        played = [t for t in times if t >= times[0] + 250_000_000]
        ros_env.spin_until(lambda: len(got) >= 2 * len(played) and len(clocks) > 10,
                           60.0, 'two loops and /clock')
    finally:
        player.close()
    stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in got]
    assert stamps[:2 * len(played)] == played + played
    clock_ns = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clocks]
    assert all(times[0] + 250_000_000 <= t <= times[-1] + 50_000_000 for t in clock_ns)


def test_player_refuses_types_it_cannot_import(ros_env, tmp_path):
    path = tmp_path / 'foreign.mcap'
    with open(path, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2')
        sid = w.register_schema('no_such_pkg/msg/Thing', 'ros2msg', b'float64 x\n')
        cid = w.register_channel('/thing', 'cdr', sid, {'offered_qos_profiles': '[]'})
        w.add_message(cid, 1, b'\0\x01\0\0' + bytes(8), 1)
        w.finish()
    with pytest.raises(PlayerError, match='cannot import message type no_such_pkg/msg/Thing'):
        Player(ros_env.node('player'), path)


def test_player_refuses_a_file_without_summary(ros_env, tmp_path):
    _synthetic_bag(tmp_path / 'ok.mcap', [10] * 5)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes((tmp_path / 'ok.mcap').read_bytes()[:-200])
    with pytest.raises(BagError, match='salvage'):
        Player(ros_env.node('player'), cut)


def _recorder_process(tmp_path, output, domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env['PYTHONPATH'] = os.pathsep.join(
        [str(BAG_SRC)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return subprocess.Popen(
        [sys.executable, '-m', 'pendulum_bag.recorder_node', '--ros-args',
         '-p', f'output:={output}', '-p', 'topics:=[/joint_states]',
         '-p', 'discovery_period_s:=0.2', '-p', 'flush_interval_s:=0.5'],
        env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _publish_until_recorded(ros_env, proc, minimum):
    """Publish JointState at ~500 Hz until the recorder's status shows ``minimum`` written."""
    talker = ros_env.node('talker')
    pub = talker.create_publisher(JointState, 'joint_states', RELIABLE)
    statuses = []
    talker.create_subscription(String, '/recorder/status',
                               lambda m: statuses.append(json.loads(m.data)), 10)
    counter = [0]

    def tick():
        if pub.get_subscription_count() > 0:
            pub.publish(joint_state(counter[0]))
            counter[0] += 1

    talker.create_timer(0.002, tick)

    def recorded_enough():
        assert proc.poll() is None, proc.stderr.read()
        return statuses and statuses[-1]['written'] >= minimum

    ros_env.spin_until(recorded_enough, 60.0, f'{minimum} messages recorded')
    return statuses[-1]['written']


def test_recorder_killed_with_sigkill_leaves_a_salvageable_file(ros_env, tmp_path):
    output = tmp_path / 'killed.mcap'
    proc = _recorder_process(tmp_path, output, ros_env.domain_id)
    try:
        written = _publish_until_recorded(ros_env, proc, 1000)
        # Let at least one flush interval pass after the status, then kill without warning.
        t_status = time.monotonic()
        ros_env.spin_until(lambda: time.monotonic() - t_status > 0.8, 10.0, 'a flush')
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    with pytest.raises(BagError, match='truncated or corrupt'):
        bag_info(output)  # the seeking reader cannot read a file without summary
    result = salvage(output, tmp_path / 'fixed.mcap')
    info = bag_info(tmp_path / 'fixed.mcap')
    assert result.recovered == info.message_count
    assert result.recovered >= written  # everything the status reported had been flushed
    messages = list(BagReader(tmp_path / 'fixed.mcap').messages())
    decoded = [decode(m.type_name, m.data) for m in messages]
    first = int(round(decoded[0].position[0] / 0.01))
    assert decoded == [joint_state(first + i) for i in range(len(decoded))]


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_recorder_closes_cleanly_on_signals(ros_env, tmp_path, sig):
    output = tmp_path / 'clean.mcap'
    proc = _recorder_process(tmp_path, output, ros_env.domain_id)
    try:
        _publish_until_recorded(ros_env, proc, 200)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert 'recorder: received' in out
    written = int(out.split('written ')[1].split(',')[0])
    with open(output, 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count == written >= 200


def test_schema_of_recorded_file_is_the_installed_definition(tmp_path):
    # Cheap cross-check that the node path and the core agree on the schema text.
    _synthetic_bag(tmp_path / 's.mcap', [1])
    with open(tmp_path / 's.mcap', 'rb') as f:
        (schema,) = make_reader(f).get_summary().schemas.values()
    assert schema.data.decode() == schema_text('sensor_msgs/msg/JointState')



def test_custom_stack_type_is_recorded_with_its_schema(ros_env, tmp_path):
    msgs = pytest.importorskip('pendulum_msgs.msg', reason='workspace not built/sourced')
    talker = ros_env.node('talker')
    pub = talker.create_publisher(msgs.JointCommand, 'joint_commands', RELIABLE)
    recorder = Recorder(ros_env.node('recorder'), tmp_path / 'cmd.mcap',
                        topics=['/joint_commands'], discovery_period_s=0.1)
    sent = []
    try:
        ros_env.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'recorder matched')
        for i in range(3):
            msg = msgs.JointCommand()
            msg.state_stamp.sec = i
            msg.effort = [0.5 * i]
            sent.append(msg)
            pub.publish(msg)
        ros_env.spin_until(lambda: recorder.writer.written == 3, 30.0, 'three commands')
    finally:
        recorder.close()
    messages = list(BagReader(tmp_path / 'cmd.mcap').messages())
    assert [decode(m.type_name, m.data) for m in messages] == sent
    assert messages[0].schema.data.decode() == schema_text('pendulum_msgs/msg/JointCommand')
    assert '\nMSG: std_msgs/Header\n' in messages[0].schema.data.decode()

