"""A node on its way out waits until its readers have what it published.

A recorder process (a reliable, keep-all reader) is stopped while the test's node publishes:
:func:`pendulum_common.node_main.flush_publishers` says which topic is not acknowledged;
let go, the recorder catches up, the flush returns nothing left behind, and the recording
has every message.
"""

import json
import signal

from pendulum_bag.core.reader import BagReader
from pendulum_bringup.processes import NodeProcess
from pendulum_common.node_main import flush_publishers
from pendulum_common.qos import COMMAND_PUBLISHER_QOS
import pytest
from std_msgs.msg import String, UInt32

TOPIC = '/flush_probe'
# Few enough to wait in the stopped reader's socket: a burst of thousands into a stopped reader
# needs the writer's repair, and Fast DDS then delivered one sample fewer than it had
# acknowledged in 8 of 36 runs (docs/recording.md): the middleware's loss, not the flush's.
COUNT = 200


@pytest.mark.slow
def test_flush_waits_for_a_reader_that_fell_behind(ros_env, tmp_path):
    bag = tmp_path / 'flush.mcap'
    node = ros_env.node('flusher')
    pub = node.create_publisher(UInt32, TOPIC, COMMAND_PUBLISHER_QOS)
    status = []
    node.create_subscription(String, 'recorder/status', lambda m: status.append(json.loads(m.data)),
                             10)
    recorder = NodeProcess('recorder', 'pendulum_bag', 'recorder',
                           ['-p', f'output:={bag}', '-p', 'discovery_period_s:=0.2',
                            '-p', f'topics:=[{TOPIC}]'], tmp_path / 'logs',
                           env={'ROS_DOMAIN_ID': str(ros_env.domain_id)}).start()
    try:
        ros_env.spin_until(lambda: status and status[-1]['matched'].get(TOPIC) == 1, 60.0,
                           'the recorder subscribed')
        recorder.process.send_signal(signal.SIGSTOP)
        try:
            for i in range(COUNT):
                pub.publish(UInt32(data=i))
            assert flush_publishers(node, timeout_s=0.5) == [TOPIC]
        finally:
            recorder.process.send_signal(signal.SIGCONT)
        assert flush_publishers(node, timeout_s=60.0) == []
        assert recorder.stop() == 0, recorder.tail()
    finally:
        recorder.stop()
    values = [v.data for _, v in BagReader(bag).decoded(topics=[TOPIC])]
    assert values == list(range(COUNT))
