"""What lossless lockstep recording costs: a lockstep golf swing, recorded, keep-all vs keep-last.

Plant, controller (swinging at once) and recorder in one process, each node on an executor and a
thread of its own (as tests/harness.py runs them). Two QoS set-ups, alternated in one run:

- ``keep_all`` (the stack's): the lockstep plant's states and ``/clock`` keep all and the
  recorder's subscriptions keep all; a full history holds the plant back;
- ``keep_last`` (the baseline): states keep the last 1000, ``/clock`` best effort, the recorder
  keeps the last 1000 (a recorder that falls further behind loses messages).

Printed: plant ticks per wall second and the speed against real time (1.5 ms a tick), median
over the repeats, and what the recorder wrote and lost.

Usage: python bench/bench_lockstep_recording.py [--ticks 3000] [--repeats 3]
"""

import argparse
import os
import statistics
import tempfile
import threading
import time

from pendulum_bag.recorder_node import Recorder
from pendulum_common.qos import CLOCK_QOS, LOCKSTEP_STREAM_QOS, STREAM_PUBLISHER_QOS
from pendulum_control.controller_node import ControllerNode
from pendulum_sim.plant_node import PlantNode
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

SETUPS = {
    'keep_all': dict(stream=LOCKSTEP_STREAM_QOS, clock=CLOCK_QOS, queue_depth=0),
    'keep_last': dict(stream=STREAM_PUBLISHER_QOS,
                      clock=QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
                      queue_depth=1000),
}


def run_once(setup, ticks, domain_id, out_dir):
    """One swing of ``ticks`` plant ticks; returns (wall seconds, recorder counts)."""
    qos = SETUPS[setup]
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    plant = PlantNode(context=context, state_qos=qos['stream'], clock_qos=qos['clock'],
                      parameter_overrides=[Parameter('clock_mode', value='lockstep'),
                                           Parameter('autostart', value=False)])
    plant.trigger_configure()
    controller = ControllerNode(context=context,
                                parameter_overrides=[Parameter('autostart', value=True)])
    recorder_node = rclpy.create_node('recorder', context=context)
    recorder = Recorder(recorder_node, os.path.join(out_dir, f'{setup}_{time.time_ns()}.mcap'),
                        discovery_period_s=0.2, queue_depth=qos['queue_depth'])
    stop = threading.Event()
    executors = []
    for node in (plant, controller, recorder_node):
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        executors.append(executor)

    def spin(executor):
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.01)
    threads = [threading.Thread(target=spin, args=(e,), daemon=True) for e in executors]
    for t in threads:
        t.start()
    try:
        deadline = time.monotonic() + 30.0
        while recorder.counts()['written_by_topic'].get('/clock', 0) == 0:
            if not plant.active:
                plant.trigger_activate()
            if time.monotonic() > deadline:
                raise TimeoutError('the recorder never got the plant')
            time.sleep(0.01)
        start, first = time.monotonic(), plant.ticks
        while plant.ticks - first < ticks:
            time.sleep(0.005)
        wall = time.monotonic() - start
        plant.trigger_deactivate()
        counts = recorder.close()
    finally:
        stop.set()
        for t in threads:
            t.join(5.0)
        for e in executors:
            e.shutdown(timeout_sec=2.0)
        for node in (plant, controller, recorder_node):
            node.destroy_node()
        rclpy.shutdown(context=context)
    return wall, counts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--ticks', type=int, default=3000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--domain-id', type=int,
                    default=int(os.environ.get('BENCH_ROS_DOMAIN_ID_LOCKSTEP', 174)))
    args = ap.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    walls = {name: [] for name in SETUPS}
    lost = {name: 0 for name in SETUPS}
    with tempfile.TemporaryDirectory() as out_dir:
        for _ in range(args.repeats):
            for name in SETUPS:
                wall, counts = run_once(name, args.ticks, args.domain_id, out_dir)
                walls[name].append(wall)
                lost[name] += counts['lost_total']
    print(f'lockstep golf swing, {args.ticks} ticks, {args.repeats} repeats, '
          f'load {os.getloadavg()[0]:.1f}')
    print(f'{"setup":<10} {"ticks/s":>8} {"x real time":>12} {"lost":>6}')
    result = {}
    for name in SETUPS:
        rate = args.ticks / statistics.median(walls[name])
        result[name] = {'ticks_per_s': rate, 'realtime_factor': rate * 0.0015,
                        'lost': lost[name]}
        print(f'{name:<10} {rate:8.0f} {rate * 0.0015:12.2f} {lost[name]:6d}')
    return result


if __name__ == '__main__':
    main()
