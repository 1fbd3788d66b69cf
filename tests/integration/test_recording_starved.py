"""A recorder stopped (SIGSTOP) in the middle of a lockstep golf shot loses nothing.

The plant, the controller and the recorder run as the installed executables; the test
watches them over DDS from its own context on its own domain. The recorder is stopped until
the plant has been held back by it (its keep-all state stream full), at least 2 s, then let go.
"""

import json
import pathlib
import signal
import time

from pendulum_bag.core.info import bag_info
from pendulum_bag.core.reader import BagReader
from pendulum_bringup.processes import NodeProcess
from pendulum_common.qos import LATCHED_QOS, STATE_QOS
from pendulum_msgs.msg import GolfImpact, PlantStatus
import pytest
from std_msgs.msg import String

PERIOD_NS = 1_500_000  # the plant's default period


def node_env(ros_env):
    # The recorder is stopped until the plant has got 5000 states ahead of it: 20 s or more on a
    # loaded machine, beyond Fast DDS's default participant lease (20 s), after which the other
    # participants declare the recorder gone and deliver it nothing more (docs/recording.md).
    # The shipped long-lease profile lets it be stopped that long.
    from ament_index_python.packages import get_package_share_directory
    profile = pathlib.Path(get_package_share_directory('pendulum_bag'),
                           'config', 'fastdds_long_lease.xml')
    return {'ROS_DOMAIN_ID': str(ros_env.domain_id),
            'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile)}


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.mark.slow
def test_a_stopped_recorder_holds_a_lockstep_shot_back_and_loses_nothing(ros_env, tmp_path):
    bag = tmp_path / 'starved.mcap'
    logs = tmp_path / 'logs'
    domain = node_env(ros_env)
    node = ros_env.node('starver')
    plant_status, impacts, recorder_status = [], [], []
    node.create_subscription(PlantStatus, 'plant/status', plant_status.append, STATE_QOS)
    node.create_subscription(GolfImpact, 'golf/impact', impacts.append, LATCHED_QOS)
    node.create_subscription(String, 'recorder/status',
                             lambda m: recorder_status.append(json.loads(m.data)), 10)

    def start(name, pkg, exe, *args):
        return NodeProcess(name, pkg, exe, list(args), logs, env=domain).start()

    def recording(*topics):
        return bool(recorder_status) and set(topics) <= set(recorder_status[-1]['topics'])

    # Not /rosout: its publishers give each message a 10 s lifespan (rcl's rosout QoS), so a
    # recorder stopped for longer (5000 states take that long on a loaded machine) is told, rightly,
    # that some expired before it could take them.
    procs = [start('recorder', 'pendulum_bag', 'recorder', '-p', f'output:={bag}',
                   '-p', 'discovery_period_s:=0.2', '-p', 'exclude_regex:=^/rosout$')]
    try:
        procs.append(start('plant', 'pendulum_sim', 'plant', '-p', 'clock_mode:=lockstep',
                           '-p', 'status_rate:=20.0'))
        ros_env.spin_until(lambda: recording('/joint_states', '/clock', '/plant/status'), 60.0,
                           'the recorder on the plant topics')
        procs.append(start('controller', 'pendulum_control', 'controller',
                           '-p', 'autostart:=true'))
        # Under way, and recorded: the recorder has the controller's commands too (a recorder
        # that meets the controller only later never gets the earlier ones: not its loss).
        ros_env.spin_until(lambda: plant_status and plant_status[-1].ticks > 1000
                           and recorder_status[-1]['written_by_topic'].get('/joint_commands', 0),
                           120.0, 'the swing under way and recorded')
        recorder = procs[0].process
        recorder.send_signal(signal.SIGSTOP)
        try:
            stopped_at = time.monotonic()
            # Stopped until the plant has waited for it (its 5000-state keep-all history full),
            # and for at least 2 s.
            ros_env.spin_until(lambda: plant_status[-1].held_back > 0
                               and time.monotonic() - stopped_at >= 2.0, 120.0,
                               'the plant held back by the stopped recorder')
            ticks_held = plant_status[-1].ticks
        finally:
            recorder.send_signal(signal.SIGCONT)
        ros_env.spin_until(lambda: impacts and plant_status[-1].ticks > ticks_held + 2000, 300.0,
                           'the shot after the recorder came back')
        assert not plant_status[-1].fault, plant_status[-1].fault_reason
        for p in reversed(procs[1:]):
            assert p.stop() == 0
        codes = procs[0].stop()
    finally:
        for p in procs:
            p.stop()
    recorder_log = procs[0].log_path.read_text()
    assert codes == 0, recorder_log  # 3 would mean the recorder lost messages
    assert 'lost 0' in recorder_log
    assert 'held back' in procs[1].log_path.read_text()

    info = bag_info(bag)
    assert {t: i.lost for t, i in info.topics.items()} == {t: 0 for t in info.topics}
    states, answered = set(), []
    for msg, value in BagReader(bag).decoded(topics=['/joint_states', '/joint_commands']):
        if msg.topic == '/joint_states':
            states.add(stamp_ns(value.header.stamp))
        else:
            answered.append(stamp_ns(value.state_stamp))
    # Every state on the plant's time grid, from the first to the last: none missing.
    assert states == set(range(0, max(states) + 1, PERIOD_NS))
    # Every state from the first answered one on has its command, in order (the first state,
    # re-offered until the first command reaches the plant, may be answered more than once).
    assert answered == sorted(answered)
    assert set(answered) == set(range(answered[0], answered[-1] + 1, PERIOD_NS))
    assert len(answered) > ticks_held
    assert info.topics['/golf/impact'].count == 1


@pytest.mark.slow
def test_a_recorder_that_lost_messages_says_so(ros_env, tmp_path):
    """A realtime plant never waits: a recorder stopped for longer than the 1000 states its
    publisher keeps loses the oldest; it counts them per topic, live, in the file, on exit."""
    bag = tmp_path / 'lossy.mcap'
    logs = tmp_path / 'logs'
    # Over UDP, as this test ran green in every earlier run: over shared memory one full suite
    # in six timed out waiting for the loss event (not diagnosed; docs/recording.md).
    domain = {**node_env(ros_env), 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
    node = ros_env.node('starver')
    plant_status, recorder_status = [], []
    node.create_subscription(PlantStatus, 'plant/status', plant_status.append, STATE_QOS)
    node.create_subscription(String, 'recorder/status',
                             lambda m: recorder_status.append(json.loads(m.data)), 10)
    recorder = NodeProcess('recorder', 'pendulum_bag', 'recorder',
                           ['-p', f'output:={bag}', '-p', 'discovery_period_s:=0.2'], logs,
                           env=domain).start()
    plant = NodeProcess('plant', 'pendulum_sim', 'plant',
                        ['-p', 'clock_mode:=realtime', '-p', 'status_rate:=20.0'], logs,
                        env=domain).start()
    try:
        ros_env.spin_until(lambda: plant_status and recorder_status
                           and recorder_status[-1]['written_by_topic'].get('/joint_states', 0)
                           > 100, 60.0, 'the recording')
        recorder.process.send_signal(signal.SIGSTOP)
        try:
            ticks = plant_status[-1].ticks
            # 3000 states while it is stopped: 2000 more than the publisher keeps.
            ros_env.spin_until(lambda: plant_status[-1].ticks > ticks + 3000, 120.0,
                               '3000 states')
        finally:
            recorder.process.send_signal(signal.SIGCONT)
        ros_env.spin_until(lambda: recorder_status[-1]['lost'].get('/joint_states', 0) > 0,
                           60.0, 'the loss in /recorder/status')
        assert plant.stop() == 0
        code = recorder.stop()
    finally:
        plant.stop()
        recorder.stop()
    log = recorder.log_path.read_text()
    assert code == 3, log
    assert 'warning: the recording is incomplete: lost /joint_states' in log
    lost = bag_info(bag).topics['/joint_states'].lost
    assert lost >= recorder_status[-1]['lost']['/joint_states'] > 0
