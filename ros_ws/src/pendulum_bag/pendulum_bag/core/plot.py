"""Generic time-series figures of ``sensor_msgs/msg/JointState`` topics (PNG, matplotlib Agg).

One figure per JointState topic: joint positions and joint velocities against time since the
start of the recording, one line per joint name. The experiment-specific figures of the papers
are drawn elsewhere; this is the quick look at any recording.
"""

from collections.abc import Iterable
import os
from pathlib import Path
from typing import Any

from pendulum_common.core.stamps import to_nanoseconds

from .errors import BagError
from .paths import confined_path, topic_file_name
from .reader import BagReader

JOINT_STATE = 'sensor_msgs/msg/JointState'


def joint_state_series(path: str | os.PathLike,
                       topics: Iterable[str] | None = None) -> dict[str, dict[str, Any]]:
    """Collect positions and velocities per joint from the JointState topics of a recording.

    Parameters
    ----------
    path : path-like
    topics : iterable of str, optional
        Restrict to these topics.

    Returns
    -------
    dict
        ``{topic: {'t': [s], 'position': {joint: [..]}, 'velocity': {joint: [..]}}}``; time is
        the header stamp relative to the first message of the file (log time if the stamp is
        zero), so plant time is plotted, not the recorder's receive time.
    """
    reader = BagReader(path)
    series, t0 = {}, None
    for msg, value in reader.decoded(topics=topics, log_time_order=True):
        if msg.type_name != JOINT_STATE:
            continue
        stamp = to_nanoseconds(value.header.stamp)
        t_ns = stamp if stamp > 0 else msg.log_time_ns
        if t0 is None:
            t0 = t_ns
        s = series.setdefault(msg.topic, {'t': [], 'position': {}, 'velocity': {}})
        index = len(s['t'])
        s['t'].append((t_ns - t0) * 1e-9)
        names = list(value.name) or [f'joint{i}' for i in range(len(value.position))]
        for field in ('position', 'velocity'):
            values = list(getattr(value, field))
            for i, name in enumerate(names):
                column = s[field].setdefault(name, [])
                # Pad a joint that appeared late so every column aligns with 't'.
                column.extend([float('nan')] * (index - len(column)))
                column.append(values[i] if i < len(values) else float('nan'))
    for s in series.values():
        for field in ('position', 'velocity'):
            for column in s[field].values():
                column.extend([float('nan')] * (len(s['t']) - len(column)))
    return series


def plot_joint_states(path: str | os.PathLike, out_dir: str | os.PathLike,
                      topics: Iterable[str] | None = None, dpi: int = 120) -> list[Path]:
    """Write ``<out_dir>/<topic>.png`` for every JointState topic.

    Parameters
    ----------
    path : path-like
    out_dir : path-like
    topics : iterable of str, optional
    dpi : int

    Returns
    -------
    list of pathlib.Path

    Raises
    ------
    BagError
        If the file is unreadable or holds no JointState messages.
    """
    import matplotlib
    matplotlib.use('Agg')  # files only; never needs a display
    import matplotlib.pyplot as plt

    series = joint_state_series(path, topics)
    if not series:
        raise BagError(str(path), f'no {JOINT_STATE} messages to plot')
    targets = {t: confined_path(out_dir, topic_file_name(t, '.png')) for t in series}
    written = []
    for topic, s in series.items():
        target = targets[topic]
        target.parent.mkdir(parents=True, exist_ok=True)
        fig, (ax_q, ax_v) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        for name, values in s['position'].items():
            ax_q.plot(s['t'], values, label=name)
        for name, values in s['velocity'].items():
            ax_v.plot(s['t'], values, label=name)
        ax_q.set_ylabel('position [rad]')
        ax_v.set_ylabel('velocity [rad/s]')
        ax_v.set_xlabel('time [s]')
        ax_q.set_title(f'{topic} ({len(s["t"])} messages)')
        for ax in (ax_q, ax_v):
            ax.grid(True, alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc='best', fontsize='small')
        fig.tight_layout()
        fig.savefig(target, dpi=dpi)
        plt.close(fig)
        written.append(target)
    return written
