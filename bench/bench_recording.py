"""Benchmark 4: recording: sustained messages/s with zero loss, and the recorder's CPU share.

Usage: python bench/bench_recording.py [--rates 667 2000 4000] [--seconds 10] [--out result.json]

For each rate, on a private domain: the recorder process (``topic_regex:=^/bench/rec$``, zstd, as
configured for the golf stack) and, as the baseline in the same run, a plain rclpy subscriber
process counting the same topic (``bench_nodes.py count``); this process publishes
``sensor_msgs/JointState`` (reliable, keep-last 10, like /joint_states) on ``/bench/rec`` on a
deadline loop at the rate for ``--seconds``. Afterwards the MCAP is read back: recorded / sent.
CPU of the recorder and of the plain subscriber (user+system over the publishing window and
the drain after it): as a share of one core, and per message received.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'bench'))
from bench_common import cpu_seconds, loadavg, report, stop_process  # noqa: E402


def one_rate(rate, seconds, tmp):
    from pendulum_bag.core.info import bag_info
    from pendulum_bringup.processes import NodeProcess
    from pendulum_common.timing import deadline_sleep
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    out = tmp / f'rec_{rate}.mcap'
    rec = NodeProcess('recorder', 'pendulum_bag', 'recorder',
                      ['-p', f'output:={out}', '-p', 'topic_regex:=^/bench/rec$',
                       '-p', 'compression:=zstd', '-p', 'discovery_period_s:=0.2'], tmp)
    rec.log_path = tmp / f'recorder_{rate}.log'
    count = subprocess.Popen([sys.executable, str(ROOT / 'bench/bench_nodes.py'), 'count',
                              '--out', str(tmp / f'count_{rate}.npz')],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rec.start()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_rec_pub', context=context)
    pub = node.create_publisher(JointState, '/bench/rec', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST))
    t0 = time.monotonic()
    while pub.get_subscription_count() < 2 and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    time.sleep(1.0)  # the recorder's discovery
    msg = JointState()
    msg.name = ['arm_joint', 'pendulum_joint']
    clock = node.get_clock()
    n = int(rate * seconds)
    period = int(1e9 / rate)
    cpu0 = cpu_seconds(rec.process.pid)
    count_cpu0 = cpu_seconds(count.pid)
    w0 = time.perf_counter()
    deadline = time.perf_counter_ns()
    late = 0
    for i in range(n):
        deadline += period
        if time.perf_counter_ns() > deadline + period:
            late += 1
        deadline_sleep(deadline)
        msg.header.stamp = clock.now().to_msg()
        msg.position = [float(i), 0.0]
        msg.velocity = [0.0, 0.0]
        msg.effort = [0.0, 0.0]
        pub.publish(msg)
    wall = time.perf_counter() - w0
    time.sleep(1.5)  # let both drain
    cpu_s = cpu_seconds(rec.process.pid) - cpu0
    count_cpu_s = cpu_seconds(count.pid) - count_cpu0
    rec.stop()
    stop_process(count)
    node.destroy_node()
    rclpy.shutdown(context=context)
    info = bag_info(out)
    topic = info.topics.get('/bench/rec')
    recorded = topic.count if topic is not None else 0
    counted = int(np.load(tmp / f'count_{rate}.npz')['count'])
    return {'rate_hz': rate, 'sent': n, 'achieved_rate_hz': n / wall, 'recorded': int(recorded),
            'lost': n - int(recorded), 'baseline_plain_subscriber_received': counted,
            'recorder_cpu_share': cpu_s / wall,
            'recorder_cpu_us_per_message': cpu_s / max(int(recorded), 1) * 1e6,
            'baseline_cpu_share': count_cpu_s / wall,
            'baseline_cpu_us_per_message': count_cpu_s / max(counted, 1) * 1e6,
            'publisher_late_periods': late}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rates', type=int, nargs='+', default=[667, 2000, 4000])
    ap.add_argument('--seconds', type=float, default=10.0)
    ap.add_argument('--out', default=None)
    args = ap.parse_args(argv)
    os.environ['ROS_DOMAIN_ID'] = os.environ.get('BENCH_ROS_DOMAIN_ID_REC', '173')
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench-rec-'))
    res = {'loadavg_before': loadavg(), 'seconds': args.seconds, 'runs': []}
    for rate in args.rates:
        res['runs'].append(one_rate(rate, args.seconds, tmp))
    res['loadavg_after'] = loadavg()
    full = [r['rate_hz'] for r in res['runs'] if r['lost'] == 0]
    res['max_lossless_rate_hz'] = max(full) if full else 0
    return report(res, print_result, args.out)


def print_result(res, log=print):
    log(f"Benchmark 4 - recording ({res['seconds']:.0f} s per rate, load {res['loadavg_before']} "
        f"-> {res['loadavg_after']})")
    log(f"  {'rate':>6} {'achieved':>9} {'sent':>7} {'recorded':>9} {'lost':>6} "
        f"{'rec CPU':>8} {'us/msg':>7} | {'plain sub':>10} {'CPU':>6} {'us/msg':>7}")
    for r in res['runs']:
        log(f"  {r['rate_hz']:>6} {r['achieved_rate_hz']:9.0f} {r['sent']:>7} {r['recorded']:>9} "
            f"{r['lost']:>6} {r['recorder_cpu_share'] * 100:7.1f}% "
            f"{r['recorder_cpu_us_per_message']:7.1f} | "
            f"{r['baseline_plain_subscriber_received']:>10} {r['baseline_cpu_share'] * 100:5.1f}% "
            f"{r['baseline_cpu_us_per_message']:7.1f}")
    log(f"  highest rate recorded without loss: {res['max_lossless_rate_hz']} msg/s")


if __name__ == '__main__':
    main()
