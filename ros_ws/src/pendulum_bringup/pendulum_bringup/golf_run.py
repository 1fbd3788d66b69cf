"""The golf experiment: node processes, the swing action, the data, the figures and summary."""

import json
import math
import pathlib
import threading

from pendulum_common.qos import LATCHED_QOS, STATE_QOS
from pendulum_msgs.action import GolfSwing
from pendulum_msgs.msg import ControllerStatus, GolfImpact
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from pendulum_bringup.experiment import progress, start_nodes, stop_nodes, wait_nodes, wall_deadline
from pendulum_bringup.golf_data import GolfData

# The paper's measurement (Sec. 4), for the summary's comparison.
PAPER = {
    'time_to_impact_s': 3.0885,
    'pre_impact_state': [-6.306, 3.203, 2.645, 35.081],
    'post_impact_state': [-6.302, 3.238, 2.536, 23.562],
}


class Observer:
    """Collects the experiment's topics in memory (for figures and the summary)."""

    def __init__(self, node):
        self.data = GolfData()
        self.impact = None
        self.lock = threading.Lock()
        node.create_subscription(JointState, 'joint_states', self._on_state, STATE_QOS)
        node.create_subscription(ControllerStatus, 'controller/status', self._on_status,
                                 STATE_QOS)
        node.create_subscription(GolfImpact, 'golf/impact', self._on_impact, LATCHED_QOS)

    def _on_state(self, msg):
        with self.lock:
            self.data.add_state(msg)

    def _on_status(self, msg):
        with self.lock:
            self.data.add_status(msg)

    def _on_impact(self, msg):
        with self.lock:
            self.impact = msg
            self.data.add_impact(msg)


def run_golf(args, params_path):
    """Run one shot; return the summary dict (raises RuntimeError/TimeoutError on failure)."""
    nodes, log_dir = start_nodes(args, params_path)
    expired = wall_deadline(args.timeout)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('experiment_golf', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    observer = Observer(node)
    client = ActionClient(node, GolfSwing, 'golf/swing')
    result = None
    try:
        wait_nodes(executor, lambda: client.server_is_ready(), expired, nodes,
                   'the golf/swing action')
        # Everyone listening before the swing starts: the controller, us, the recorder.
        listeners = 3 if args.record else 2
        wait_nodes(executor, lambda: node.count_subscribers('/joint_states') >= listeners, expired,
             nodes, 'the subscribers of /joint_states')
        if args.record:
            wait_nodes(executor, lambda: node.count_subscribers('/controller/status') >= 2
                 and node.count_subscribers('/golf/impact') >= 3, expired, nodes,
                 'the recorder')
        feedback = {}
        goal = GolfSwing.Goal(target_speed=args.target_speed, ball_position=0.0)
        send = client.send_goal_async(goal, feedback_callback=lambda f: feedback.update(
            fb=f.feedback))
        wait_nodes(executor, send.done, expired, nodes, 'goal acceptance')
        handle = send.result()
        if not handle.accepted:
            raise RuntimeError('the controller rejected the swing goal')
        future = handle.get_result_async()

        def show():
            fb = feedback.get('fb')
            with observer.lock:
                t = observer.data.last_time()
            if fb is not None:
                progress(f'golf [{args.clock}] t={t:6.2f} s  phase={fb.phase:<15} '
                         f'head={fb.head_speed:6.2f} m/s  E={fb.energy:7.2f} J', args.quiet)
            return future.done()

        wait_nodes(executor, show, expired, nodes, 'the shot')
        result = future.result().result
        # Let the latched impact and the last states arrive before stopping.
        wait_nodes(executor, lambda: observer.impact is not None or not result.success, expired,
             nodes, 'the impact message')
        progress('', args.quiet)
    finally:
        codes = stop_nodes(nodes)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    return finish(args, observer, result, codes, log_dir)


def finish(args, observer, result, codes, log_dir):
    data = observer.data
    summary = {'experiment': 'golf', 'clock_mode': args.clock, 'success': bool(
        result is not None and result.success and observer.impact is not None),
        'message': result.message if result is not None else 'no result',
        'node_exit_codes': codes, 'logs': str(log_dir)}
    if observer.impact is not None:
        imp = observer.impact
        pre, post = list(imp.pre_state), list(imp.post_state)
        summary.update({
            'time_to_impact_s': result.time_to_impact,
            'head_speed_mps': imp.head_speed,
            'pre_impact_state': pre,
            'post_impact_state': post,
            'base_error_at_impact_rad': math.remainder(pre[0], 2 * math.pi),
            'velocity_ratio_post_pre': post[3] / pre[3] if pre[3] else float('nan'),
            'ball': {
                'speed_mps': imp.ball_speed,
                'launch_deg': math.degrees(imp.launch_angle),
                'spin_rpm': imp.spin * 60.0 / (2 * math.pi),
                'carry_m': imp.carry,
                'apex_m': imp.apex,
                'flight_time_s': imp.flight_time,
            },
        })
    summary['samples'] = {'joint_states': len(data.t), 'controller_status': len(data.status_t)}
    summary['phase_times_s'] = data.phase_entries()
    summary['paper'] = PAPER
    if args.record:
        summary['recording'] = str(args.record)
    if args.figures:
        # With a recording, draw from it: the figures then show what the bag holds.
        source = GolfData.from_recording(args.record) if args.record else data
        summary['figures'] = [str(p) for p in source.figures(pathlib.Path(args.figures))]
        summary['figures_from'] = str(args.record) if args.record else 'live topics'
    if args.summary:
        path = pathlib.Path(args.summary)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(summary, indent=2) + '\n')
    return summary
