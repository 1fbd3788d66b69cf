"""Benchmarks 1 (tick) and 2 (loop latency), measured from the recording, as a user sees it.

One run of ``experiment golf --clock realtime --record X.mcap --summary S.json --quiet`` (the
stack as users start it: plant, controller, recorder, orchestrator) and, beside it on the same
ROS domain and recorded by the same recorder, the **naive pair** (bench/naive_pair.py): a plain
rclpy ``create_timer(0.0015)`` publishing ``JointState`` on ``/naive/joint_states`` and a plain
echo node answering each with a ``JointCommand`` on ``/naive/joint_commands``, both
``rclpy.spin`` in processes of their own, with the stack's QoS.

The bag is read with the project's reader (``pendulum_bag.core.reader.BagReader``: receipt
time at the recorder and the decoded message). Over the window in which the stack's loop is
closed (its first to its last command at the recorder) both loops get the figures of
bench/loop_metrics.py: the share of late periods (state-stamp period > 1.5 x 1.5 ms), the share
of states answered within the period (command receipt - state receipt, matched by
``state_stamp``; unanswered counts as a miss), the loop latency p50/p99/max (that difference)
and the delivery delay (receipt - stamp) p1/p50/p99, whose p1 must be >= 0 (else the stamps are
not times of the recorder's clock: flagged).

Usage: python bench/realtime_recorded.py [--runs 1] [--composed] [--domain N] [--out r.json]
(``--composed`` passes ``--composed`` to the experiment: plant and controller in one process,
where the ``experiment`` executable offers it).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

from bench_common import loadavg, report, stop_process
import loop_metrics

ROOT = pathlib.Path(__file__).resolve().parents[1]
PERIOD_S = 0.0015
STACK = {'states': '/joint_states', 'commands': '/joint_commands'}
NAIVE = {'states': '/naive/joint_states', 'commands': '/naive/joint_commands'}
STARTUP_S = 2.0
EXPERIMENT_TIMEOUT_S = 240.0


def experiment_offers(flag: str, env: dict[str, str]) -> bool:
    """Whether the installed ``experiment`` executable knows ``flag`` (from its ``--help``)."""
    try:
        out = subprocess.run(['experiment', 'golf', '--help'], env=env, capture_output=True,
                             text=True, timeout=60).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return flag in out


def read_streams(bag: str | pathlib.Path) -> dict[str, loop_metrics.Stream]:
    """The stack's and the naive pair's :class:`loop_metrics.Stream` from a recording."""
    from pendulum_bag.core.reader import BagReader
    from pendulum_common.core.stamps import to_nanoseconds
    cols = {t: ([], []) for pair in (STACK, NAIVE) for t in pair.values()}
    state_topics = {STACK['states'], NAIVE['states']}
    for msg, value in BagReader(bag).decoded(topics=list(cols)):
        stamp = value.header.stamp if msg.topic in state_topics else value.state_stamp
        key, receipt = cols[msg.topic]
        key.append(to_nanoseconds(stamp))
        receipt.append(msg.log_time_ns)
    return {name: loop_metrics.Stream.of(*cols[pair['states']], *cols[pair['commands']])
            for name, pair in (('stack', STACK), ('naive', NAIVE))}


def measure(bag: str | pathlib.Path) -> dict:
    """Both loops' figures over the stack's closed-loop window (see the module docstring)."""
    streams = read_streams(bag)
    # No stack command, no closed loop: an empty window for both, not the naive pair's whole run.
    window = loop_metrics.closed_window(streams['stack'].command_receipt) or (0, -1)
    out = {'window_s': max(window[1] - window[0], 0) * 1e-9}
    for name, stream in streams.items():
        out[name] = loop_metrics.loop_figures(stream, window, int(PERIOD_S * 1e9))
    return out


def run_once(tmp: pathlib.Path, env: dict[str, str], composed: bool = False,
             log: Callable[[str], None] = print) -> dict:
    """One experiment with the naive pair beside it; the figures and the experiment's own."""
    bag, summary = tmp / 'golf.mcap', tmp / 'summary.json'
    naive = {role: subprocess.Popen(  # noqa: SIM115 - the log lives as long as the process
        [sys.executable, str(ROOT / 'bench/naive_pair.py'), role, '--period', str(PERIOD_S)],
        env=env, stdout=subprocess.DEVNULL, stderr=open(tmp / f'naive_{role}.log', 'w'))
        for role in ('echo', 'talker')}
    cmd = ['experiment', 'golf', '--clock', 'realtime', '--record', str(bag), '--summary',
           str(summary), '--quiet', '--timeout', str(EXPERIMENT_TIMEOUT_S - 30)]
    if composed:
        cmd.append('--composed')
    try:
        # The naive pair publishing before the recorder comes up: it is discovered at once.
        time.sleep(STARTUP_S)
        t0 = time.monotonic()
        with open(tmp / 'experiment.log', 'w') as out:
            code = subprocess.run(cmd, env=env, stdout=out, stderr=subprocess.STDOUT,
                                  timeout=EXPERIMENT_TIMEOUT_S).returncode
        wall = time.monotonic() - t0
    finally:
        naive_codes = {role: stop_process(p) for role, p in naive.items()}
    result = {'experiment_exit': code, 'experiment_wall_s': round(wall, 2),
              'naive_exit_codes': naive_codes, 'logs': str(tmp)}
    if summary.exists():
        s = json.loads(summary.read_text())
        result['shot'] = {k: s.get(k) for k in ('success', 'time_to_impact_s', 'head_speed_mps',
                                                'base_error_at_impact_rad', 'node_exit_codes')}
    if not bag.exists():
        raise RuntimeError(f'no recording (experiment exit {code}; see {tmp}/experiment.log)')
    result.update(measure(bag))
    log(f"  run: window {result['window_s']:.2f} s, shot "
        f"{result.get('shot', {}).get('success')}, logs {tmp}")
    return result


def run(runs: int = 1, composed: bool = False, domain: int | None = None,
        log: Callable[[str], None] = print) -> dict:
    """``runs`` experiments, each with the naive pair beside it; JSON-able figures.

    Parameters
    ----------
    runs : int
        Repetitions (each its own experiment and recording).
    composed : bool
        Run the experiment with ``--composed`` (plant and controller in one process).
    domain : int, optional
        ROS domain (default ``BENCH_ROS_DOMAIN_ID`` or 171).
    log : callable
        Progress lines.

    Returns
    -------
    dict
        ``machine``, ``loadavg_before``/``after``, ``period_ms``, ``runs`` (each with
        ``stack`` and ``naive`` figures, see :func:`loop_metrics.loop_figures`).

    Raises
    ------
    RuntimeError
        ``composed`` asked of an ``experiment`` that has no ``--composed``.
    """
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain if domain is not None
                               else env.get('BENCH_ROS_DOMAIN_ID', 171))
    if composed and not experiment_offers('--composed', env):
        raise RuntimeError('the installed experiment has no --composed option yet')
    res = {'machine': {'cores': os.cpu_count(), 'platform': platform.platform(),
                       'python': platform.python_version()},
           'command': 'experiment golf --clock realtime --record'
                      + (' --composed' if composed else ''),
           'period_ms': PERIOD_S * 1e3, 'loadavg_before': loadavg(), 'runs': []}
    log(f"  realtime golf, recorded, with the naive pair ({runs} run(s), "
        f"domain {env['ROS_DOMAIN_ID']}) ...")
    for _ in range(runs):
        tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench-rec-'))
        res['runs'].append(run_once(tmp, env, composed, log))
    res['loadavg_after'] = loadavg()
    return res


def _fmt(v: float, scale: float = 1.0, digits: int = 3) -> str:
    return 'n/a' if v is None or v != v else f'{v * scale:.{digits}f}'


ROWS = (
    ('states in the window', lambda f: str(f['states'])),
    ('late periods (> 1.5 T) [%]', lambda f: _fmt(f['late_share'], 100, 2)),
    ('answered within T [%]', lambda f: _fmt(f['in_time_share'], 100, 2)),
    ('answered at all [%]', lambda f: _fmt(f['answered_share'], 100, 2)),
    ('loop latency p50 [ms]', lambda f: _fmt(f['latency']['p50_ms'])),
    ('loop latency p99 [ms]', lambda f: _fmt(f['latency']['p99_ms'])),
    ('loop latency max [ms]', lambda f: _fmt(f['latency']['max_ms'])),
    ('delivery p1 [ms]', lambda f: _fmt(f['delivery']['p1_ms'])
        + ('' if f['stamps_real'] else ' (!)')),
    ('delivery p50 [ms]', lambda f: _fmt(f['delivery']['p50_ms'])),
    ('delivery p99 [ms]', lambda f: _fmt(f['delivery']['p99_ms'])),
)


def print_result(res: dict, log: Callable[[str], None] = print) -> None:
    """One table per run: the stack beside the naive pair; the machine and its load."""
    log(f"Benchmarks 1+2 - realtime golf from its recording ({res['command']}), period "
        f"{res['period_ms']} ms; machine {res['machine']['cores']} cores, "
        f"{res['machine']['platform']}; load {res['loadavg_before']} -> {res['loadavg_after']}")
    for i, r in enumerate(res['runs']):
        shot = r.get('shot') or {}
        log(f"  run {i + 1}: closed loop {r['window_s']:.2f} s, shot success "
            f"{shot.get('success')}, experiment exit {r['experiment_exit']}")
        log(f"  {'':<28} {'stack':>12} {'naive pair':>12}")
        for name, get in ROWS:
            log(f"  {name:<28} {get(r['stack']):>12} {get(r['naive']):>12}")
        if not r['stack']['states']:
            log('  (!) the stack never closed its loop (no command recorded): see '
                f"{r['logs']}/experiment.log")
            continue
        for who in ('stack', 'naive'):
            if r[who]['states'] and not r[who]['stamps_real']:
                log(f'  (!) {who}: delivery p1 < 0, states received before their stamp: '
                    "the stamps are not times of the recorder's clock")


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--runs', type=int, default=1, help='repetitions')
    ap.add_argument('--composed', action='store_true',
                    help='plant and controller in one process (experiment --composed)')
    ap.add_argument('--domain', type=int, default=None, help='ROS domain id')
    ap.add_argument('--out', default=None, help='JSON file to write')
    args = ap.parse_args(argv)
    try:
        res = run(args.runs, args.composed, args.domain)
    except RuntimeError as exc:
        print(f'realtime_recorded: error: {exc}', file=sys.stderr)
        raise SystemExit(2) from None
    return report(res, print_result, args.out)


if __name__ == '__main__':
    main()
