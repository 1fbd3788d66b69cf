"""The golf figures are drawn from a recording; bad recordings give one-line errors."""

import math

from pendulum_bag.core.writer import BagWriter
from pendulum_bringup.figures_cli import main
from pendulum_msgs.msg import GolfImpact, GolfStatus
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState


def write_shot(path, n=400, dt=0.0015):
    writer = BagWriter(path, compression='none')
    writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    writer.add_topic('/controller/status', 'pendulum_msgs/msg/GolfStatus')
    writer.add_topic('/golf/impact', 'pendulum_msgs/msg/GolfImpact')
    t0 = 1_000_000_000_000
    for k in range(n):
        ns = t0 + int(k * dt * 1e9)
        js = JointState(name=['arm_joint', 'pendulum_joint'])
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        js.position = [0.01 * k, math.pi + 0.1 * k]
        js.velocity = [1.0, 30.0]
        js.effort = [5.0, 0.0]
        writer.write('/joint_states', serialize_message(js), ns, ns)
        if k % 4 == 0:
            st = GolfStatus(phase='accelerate', energy=1.0, rho1=0.1, rho2=0.2, rho3=0.3)
            st.header.stamp = js.header.stamp
            writer.write('/controller/status', serialize_message(st), ns, ns)
    imp = GolfImpact(ball_speed=40.0, launch_angle=0.2, spin=150.0, carry=90.0)
    imp.header.stamp = js.header.stamp
    writer.write('/golf/impact', serialize_message(imp), ns, ns)
    writer.close()


def test_figures_from_a_recording(tmp_path, capsys):
    bag = tmp_path / 'shot.mcap'
    write_shot(bag)
    assert main(['golf', str(bag), '--out', str(tmp_path / 'fig')]) == 0
    names = sorted(p.name for p in (tmp_path / 'fig').iterdir())
    assert names == ['fig03_head_speed.png', 'fig04_pendulum.png', 'fig05_rho.png',
                     'fig08_base.png', 'fig13_ball_trajectory.png']
    assert all((tmp_path / 'fig' / n).stat().st_size > 10_000 for n in names)


def test_the_status_is_read_by_field_from_a_recording(tmp_path):
    from pendulum_bringup.golf_data import GolfData
    bag = tmp_path / 'shot.mcap'
    write_shot(bag, n=40)
    data = GolfData.from_recording(bag)
    assert len(data.t) == 40 and len(data.status_t) == 10
    assert data.rho[0] == (0.1, 0.2, 0.3)
    assert data.phase_entries() == {'accelerate': 0.0}
    assert data.impact.carry == 90.0


@pytest.mark.parametrize('content', [b'', b'not an mcap file at all', b'\x89MCAP0\r\n' + b'\0' * 7])
def test_bad_recordings_give_one_line_errors(tmp_path, capsys, content):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(content)
    assert main(['golf', str(bad), '--out', str(tmp_path / 'fig')]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith('figures: error:') and '\n' not in err
