"""Faults across processes: a controller killed mid-swing, a plant restarted under a controller.

The nodes run as the installed executables (as `ros2 run` would start them); the
test observes them over DDS from its own private context.
"""

import re
import signal
import time

from pendulum_bag.core.reader import BagReader
from pendulum_bringup.processes import NodeProcess
from pendulum_msgs.action import GolfSwing
from pendulum_msgs.msg import JointCommand, PlantStatus
import pytest
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

WATCHDOG = 0.25  # [s] generous for a loaded 2-core machine (Python over DDS); default 0.01
# The watcher spins only inside spin_until and falls behind the 667 Hz streams on a loaded
# machine: with the nodes' keep-last 10 it lost states, and the first zero-effort state it saw
# came 0.17 s after the first the plant published. It keeps as much as the publishers (1.5 s).
WATCH_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Processes:
    """Node processes on the test's own ROS domain."""

    def __init__(self, log_dir, domain_id):
        self.log_dir = log_dir
        self.env = {'ROS_DOMAIN_ID': str(domain_id)}
        self.started = {}

    def start(self, name, pkg, exe, *ros_args):
        p = NodeProcess(name, pkg, exe, list(ros_args), self.log_dir, env=self.env).start()
        self.started[name] = p
        return p

    def stop_all(self):
        for p in self.started.values():
            p.stop(timeout=10.0)


@pytest.fixture
def procs(tmp_path, ros_env):
    p = Processes(tmp_path / 'logs', ros_env.domain_id)
    try:
        yield p
    finally:
        p.stop_all()


class Watcher:
    """The test's view of the streams. Its messages are handled only while the test spins, so
    every time is a stamp (plant time; the controller's clock for commands), never the moment
    the watcher got to a message."""

    def __init__(self, env):
        self.node = env.node('fault_watcher')
        self.states, self.status, self.commands = [], [], []
        self.node.create_subscription(JointState, 'joint_states', self._on_state, WATCH_QOS)
        self.node.create_subscription(PlantStatus, 'plant/status', self.status.append, WATCH_QOS)
        self.node.create_subscription(JointCommand, 'joint_commands',
                                      lambda m: self.commands.append(stamp_s(m)), WATCH_QOS)

    def _on_state(self, msg):
        self.states.append((stamp_s(msg), msg.effort[0], msg.velocity[1]))

    def swinging(self):
        return any(abs(v) > 3.0 for _, _, v in self.states[-50:])

    def last_status(self, pred):
        return bool(self.status) and pred(self.status[-1])


def start_swing(env, watcher, command_readers):
    """Start the controller's swing (an action goal) once the controller has met every other
    participant: the plant, the watcher and the ``command_readers`` - 1 other readers of
    ``/joint_commands``.

    Fast DDS's shared-memory transport checks a peer's port the first time it sends there and,
    if the peer's listener has been idle, sleeps a third of a second (its port_wait_timeout,
    healthy_check_timeout_ms / 3) while holding the participant's send lock. A controller that
    meets a participant mid-swing stops commanding for 0.33 s: the plant's watchdog trips and
    the controller disarms on the gap in the states. With autostart the swing began at the first
    state, while the controller could still be meeting the watcher or the recorder (the first
    contact came up to 2.5 s after it started, 0.3 s into the swing).
    """
    node = watcher.node
    # The watcher and the recorder have the controller's publisher: it has written to both.
    env.spin_until(lambda: node.count_publishers('/joint_commands') == 1
                   and node.count_subscribers('/joint_commands') >= command_readers, 60.0,
                   'the controller discovered by every participant')
    client = ActionClient(node, GolfSwing, 'golf/swing')
    env.spin_until(client.server_is_ready, 30.0, 'the golf/swing action server')
    sent = client.send_goal_async(GolfSwing.Goal())  # the configured shot
    env.spin_until(sent.done, 30.0, 'the swing goal accepted')
    assert sent.result().accepted
    return client


def plant_args(*extra):
    return ('-p', 'clock_mode:=realtime', '-p', f'watchdog_timeout:={WATCHDOG}',
            '-p', 'status_rate:=20.0', *extra)


@pytest.mark.slow
def test_killed_controller_leaves_the_plant_safe_and_the_recording_valid(ros_env, procs,
                                                                          tmp_path):
    bag = tmp_path / 'fault.mcap'
    watcher = Watcher(ros_env)
    recorder = procs.start('recorder', 'pendulum_bag', 'recorder', '-p', f'output:={bag}')
    procs.start('plant', 'pendulum_sim', 'plant', *plant_args())
    # The controller starts once the recorder listens to the states, so that its discovery
    # does not fall into the swing.
    ros_env.spin_until(lambda: watcher.node.count_subscribers('/joint_states') >= 2, 60.0,
                       'the recorder on /joint_states')
    controller = procs.start('controller', 'pendulum_control', 'controller')
    start_swing(ros_env, watcher, command_readers=3)  # plant, recorder, watcher
    ros_env.spin_until(watcher.swinging, 180.0, 'the swing')
    # The plant may hear the controller before the watcher does: participants that miss each
    # other's first announcements meet at the next one, up to 3 s later, and the swing is seen
    # about 0.8 s after the first command. Killed before the watcher heard a command, the test
    # had no last command to time the zero effort from.
    ros_env.spin_until(lambda: watcher.commands, 30.0, "the controller's commands")
    ros_env.spin_until(lambda: watcher.last_status(lambda s: s.watchdog_armed), 30.0,
                       'an armed watchdog')
    kill_sent = time.time()
    controller.process.send_signal(signal.SIGKILL)
    controller.process.wait(10.0)
    killed_at = time.time()
    deadline = killed_at + WATCHDOG + 0.1
    ros_env.spin_until(lambda: watcher.last_status(lambda s: s.fault), 30.0, 'the fault')
    first_fault = next(s for s in watcher.status if s.fault)
    assert stamp_s(first_fault) > kill_sent, f'a fault before the kill: {first_fault.fault_reason}'
    reason = watcher.status[-1].fault_reason
    assert 'watchdog' in reason
    # It waited the whole timeout (measured by the plant on its steady clock), never less.
    assert float(re.search(r'no command for ([0-9.]+) s', reason).group(1)) >= WATCHDOG
    assert list(watcher.status[-1].applied_effort) == [0.0, 0.0]
    # Every command was sent before the kill, and the watcher takes one message of each
    # subscription in turn: once it has the states past the deadline it has all the commands.
    ros_env.spin_until(lambda: watcher.states[-1][0] > deadline, 30.0, 'the states past the kill')
    last_command = max(watcher.commands)

    def zero_after_last_command():
        return [t for t, effort, _ in watcher.states if t > last_command and effort == 0.0]
    ros_env.spin_until(zero_after_last_command, 30.0, 'a zero-effort state')
    t_zero = zero_after_last_command()[0]
    # How soon after the last command the effort reached zero depends on the machine's load
    # (the command's way to the plant, the loop's scheduling): a figure for the benchmarks, not
    # a test. What holds on any machine: once zero, it stays zero.
    after = [effort for t, effort, _ in watcher.states if t > t_zero]
    assert all(e == 0.0 for e in after)

    assert recorder.stop() == 0  # SIGINT: a clean close
    reader = BagReader(bag)
    summary = reader.summary()
    assert summary is not None, 'the recording has no summary'
    topics = {ch.topic: summary.statistics.channel_message_counts.get(cid, 0)
              for cid, ch in summary.channels.items()}
    assert topics.get('/joint_states', 0) > 100 and topics.get('/plant/status', 0) > 0


@pytest.mark.slow
def test_controller_stops_commanding_a_restarted_plant(ros_env, procs):
    # Lockstep: the break in the state stream is under test, not the realtime watchdog, and a
    # lockstep swing survives a stall of the controller (a 0.33 s one of Fast DDS's shared
    # memory, see start_swing, ended a realtime swing before the restart in 3 of 56 runs).
    args = ('-p', 'clock_mode:=lockstep', '-p', 'status_rate:=20.0')
    watcher = Watcher(ros_env)
    plant = procs.start('plant', 'pendulum_sim', 'plant', *args)
    procs.start('controller', 'pendulum_control', 'controller')
    start_swing(ros_env, watcher, command_readers=2)  # plant, watcher
    ros_env.spin_until(watcher.swinging, 180.0, 'the swing')
    plant.process.send_signal(signal.SIGKILL)
    plant.process.wait(10.0)
    # Statuses of the old plant may still wait in the watcher's queue (it is served only while
    # the test spins): they came after a clear() of the list, armed and counting commands. The
    # new plant's are the ones stamped after its start (its clock is the system clock).
    started = time.time()
    procs.start('plant2', 'pendulum_sim', 'plant', *args)

    def new_plant():
        return [s for s in watcher.status if stamp_s(s) > started]
    ros_env.spin_until(lambda: len(new_plant()) >= 20, 60.0, 'a second of the new plant')
    # The controller saw the break in the state stream (plant time back to 0) and disarmed: it
    # commands nothing, and the new plant goes on re-offering its first state.
    status = new_plant()
    assert all(s.commands_received == 0 and not s.watchdog_armed for s in status)
    assert not status[-1].fault

