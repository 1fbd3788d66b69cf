"""The double pendulum experiment: node processes, the transfer action, figures and summary.

``experiment double --path DD-UD-UU`` (Fig. 11, paths 11 and 9) or ``--path DD-UD-LC-UU``
(Fig. 12, paths 11, 16 and 13); any chain the machine knows
(:data:`pendulum_control.core.double_transfer.LEGS`).
"""

import json
import math
import pathlib
import threading

from pendulum_common.core.stamps import to_seconds
from pendulum_common.qos import STATE_QOS
from pendulum_msgs.action import StateTransfer
from pendulum_msgs.msg import ControllerStatus
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from pendulum_bringup.experiment import progress, start_nodes, stop_nodes, wait_nodes, wall_deadline

DEFAULT_PATH = 'DD-UD-UU'


class Observer:
    """Joint states and controller status in memory."""

    def __init__(self, node):
        self.t, self.x, self.status_t, self.phase = [], [], [], []
        self.lock = threading.Lock()
        node.create_subscription(JointState, 'joint_states', self._on_state, STATE_QOS)
        node.create_subscription(ControllerStatus, 'controller/status', self._on_status,
                                 STATE_QOS)

    def _on_state(self, msg):
        with self.lock:
            self.t.append(to_seconds(msg.header.stamp))
            self.x.append([*msg.position[:3], *msg.velocity[:3]])

    def _on_status(self, msg):
        with self.lock:
            self.status_t.append(to_seconds(msg.header.stamp))
            self.phase.append(msg.phase)

    def phase_entries(self):
        """``[(t, phase), ...]`` at each change of phase in the status stream."""
        out = []
        for t, ph in zip(self.status_t, self.phase, strict=False):
            if not out or out[-1][1] != ph:
                out.append((t, ph))
        return out


def plot_transfer(t, x, phase_entries, path, out_png, title=None):
    """Fig. 11/12 style: theta0, theta1, theta2 against time, phases shaded. Returns the path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    t = np.asarray(t)
    x = np.asarray(x)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    labels = [r'$\theta_0$ arm [rad]', r'$\theta_1$ link 1 [rad]', r'$\theta_2$ link 2 [rad]']
    for i, ax in enumerate(axes):
        # Links wrapped to [-pi/2, 3pi/2): up (0) and down (pi) both away from the cut.
        y = x[:, i] if i == 0 else (np.remainder(x[:, i] + 0.5 * math.pi, 2 * math.pi)
                                    - 0.5 * math.pi)
        ax.plot(t, y, lw=0.8)
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
        if i:
            ax.set_yticks([-0.5 * math.pi, 0, 0.5 * math.pi, math.pi, 1.5 * math.pi])
            ax.set_yticklabels([r'$-\pi/2$', '0 (up)', r'$\pi/2$', r'$\pi$ (down)',
                                r'$3\pi/2$'])
    ends = [e[0] for e in phase_entries[1:]] + [t[-1] if len(t) else 0.0]
    for k, ((t0, ph), t1) in enumerate(zip(phase_entries, ends, strict=True)):
        for ax in axes:
            ax.axvspan(t0, t1, color=f'C{k % 8}', alpha=0.08)
        axes[0].text(t0, axes[0].get_ylim()[1], ph, fontsize=7, va='top', rotation=90)
    axes[-1].set_xlabel('time [s]')
    fig.suptitle(title or f'State transfer {path}')
    fig.tight_layout()
    out_png = pathlib.Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def figure_name(path):
    return {'DD-UD-UU': 'fig11_DD-UD-UU.png',
            'DD-UD-LC-UU': 'fig12_DD-UD-LC-UU.png'}.get(path, f'transfer_{path}.png')


def run_double(args, params_path):
    """Run one chain; return the summary dict."""
    path = (getattr(args, 'path', None) or DEFAULT_PATH).upper()
    target = path.split('-')[-1]
    nodes, log_dir = start_nodes(args, params_path)
    expired = wall_deadline(args.timeout)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('experiment_double', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    observer = Observer(node)
    client = ActionClient(node, StateTransfer, 'double/transfer')
    result = None
    feedback = {}
    try:
        wait_nodes(executor, lambda: client.server_is_ready(), expired, nodes,
             'the double/transfer action')
        listeners = 3 if args.record else 2
        wait_nodes(executor, lambda: node.count_subscribers('/joint_states') >= listeners, expired,
             nodes, 'the subscribers of /joint_states')
        send = client.send_goal_async(StateTransfer.Goal(target=target, path=path),
                                      feedback_callback=lambda f: feedback.update(
                                          fb=f.feedback))
        wait_nodes(executor, send.done, expired, nodes, 'goal acceptance')
        handle = send.result()
        if not handle.accepted:
            raise RuntimeError(f'the controller rejected the transfer goal {path}')
        future = handle.get_result_async()

        def show():
            fb = feedback.get('fb')
            with observer.lock:
                t = observer.t[-1] if observer.t else 0.0
            if fb is not None:
                progress(f'double {path} [{args.clock}] t={t:6.2f} s  phase={fb.phase:<14} '
                         f'at={fb.equilibrium or "-":<3}', args.quiet)
            return future.done()

        wait_nodes(executor, show, expired, nodes, f'the transfer {path}')
        result = future.result().result
        progress('', args.quiet)
    finally:
        codes = stop_nodes(nodes)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    return finish(args, path, observer, result, codes, log_dir)


def _phase_times(entries, t_end):
    out = {}
    ends = [e[0] for e in entries[1:]] + [t_end]
    for (t0, ph), t1 in zip(entries, ends, strict=True):
        out[ph] = out.get(ph, 0.0) + (t1 - t0)
    return out


def finish(args, path, observer, result, codes, log_dir):
    entries = observer.phase_entries()
    t_end = observer.t[-1] if observer.t else 0.0
    t0 = entries[0][0] if entries else 0.0
    hold = 0.0
    if result is not None and 'held ' in result.message:
        try:
            hold = float(result.message.split('held ')[1].split(' s')[0])
        except ValueError:
            hold = 0.0
    summary = {
        'experiment': 'double', 'clock_mode': args.clock, 'path': path,
        'success': bool(result is not None and result.success),
        'message': result.message if result is not None else 'no result',
        'path_taken': result.path_taken if result is not None else '',
        'time_s': result.time if result is not None else None,
        'hold_s': hold,
        'phase_entries': [(round(t - t0, 4), ph) for t, ph in entries],
        'phase_times_s': _phase_times(entries, t_end),
        'samples': {'joint_states': len(observer.t), 'controller_status': len(observer.phase)},
        'node_exit_codes': codes, 'logs': str(log_dir),
    }
    if args.record:
        summary['recording'] = str(args.record)
    if args.figures and observer.t:
        out = pathlib.Path(args.figures) / figure_name(path)
        ts = [t - t0 for t in observer.t]
        summary['figures'] = [str(plot_transfer(
            ts, observer.x, [(t - t0, ph) for t, ph in entries], path, out))]
    if args.summary:
        p = pathlib.Path(args.summary)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(summary, indent=2) + '\n')
    return summary
