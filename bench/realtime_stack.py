"""Benchmarks 1 (tick) and 2 (loop latency): one run of the golf stack in real time.

Starts, on a private ROS domain, the plant (``clock_mode:=realtime``, config/golf.yaml: 1.5 ms,
SCHED_FIFO 50 where permitted), the controller (``autostart:=true``: it answers every state),
the recorder (all topics, to a temporary MCAP), and beside them, in the same run, the baselines:
a plain rclpy timer at 1.5 ms publishing the same JointState (bench/bench_nodes.py ``timer``), a
minimal echo node driven by ``spin_once`` answering it (``echo``), and a separate subscriber
(``listen``) receiving both state streams and the commands.

The plant runs with the trace of its loop on (bench/traced_plant.py: its own publication times,
and the latency of the command answering each state as its loop thread received it). The first
``--warmup`` seconds are discarded.

Usage: python bench/realtime_stack.py [--duration 60] [--out result.json] (prints both tables;
the JSON has ``tick`` and ``loop_latency``, as in docs/benchmarks.json).
"""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from bench_common import cpu_seconds, report
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'ros_ws/src/pendulum_bringup/config/golf.yaml'
PERIOD = 0.0015
CONTROLLER_FIFO = 45


def machine():
    return {'cores': os.cpu_count(), 'loadavg_1_5_15': [round(v, 2) for v in os.getloadavg()],
            'python': sys.version.split()[0]}


def period_stats(times_ns, period=PERIOD):
    """Periods between successive times [ms] and their deviation from ``period``."""
    t = np.asarray(times_ns, dtype=np.int64)
    if t.size < 3:
        return {'n': int(t.size)}
    p = np.diff(t) * 1e-6
    dev = np.abs(p - period * 1e3)
    return {
        'n': int(p.size), 'mean_ms': float(p.mean()), 'p50_ms': float(np.percentile(p, 50)),
        'p99_ms': float(np.percentile(p, 99)), 'p999_ms': float(np.percentile(p, 99.9)),
        'max_ms': float(p.max()), 'dev_p99_ms': float(np.percentile(dev, 99)),
        'late_share': float(np.mean(p > period * 1e3 + 0.15)),
        'overruns': int(np.sum(p >= 2 * period * 1e3)),
    }


def latency_stats(lat_ns, in_time):
    lat = np.asarray(lat_ns, dtype=float) * 1e-6
    ok = np.isfinite(lat)
    if not ok.any():
        return {'n': 0}
    lat = lat[ok]
    return {'n': int(np.size(in_time)), 'answered': int(lat.size),
            'p50_ms': float(np.percentile(lat, 50)), 'p99_ms': float(np.percentile(lat, 99)),
            'max_ms': float(lat.max()), 'in_time_share': float(np.mean(in_time))}


def _answers(state_key_ns, state_t_ns, reply_key_ns, reply_t_ns):
    """Latency of the first reply to each state, and whether it came before the next state."""
    first = {}
    for k, t in zip(reply_key_ns.tolist(), reply_t_ns.tolist(), strict=True):
        if k not in first:
            first[k] = t
    lat = np.full(len(state_key_ns), np.nan)
    in_time = np.zeros(len(state_key_ns), dtype=bool)
    for i, (k, t) in enumerate(zip(state_key_ns.tolist(), state_t_ns.tolist(), strict=True)):
        r = first.get(k)
        if r is not None:
            lat[i] = r - t
            nxt = state_t_ns[i + 1] if i + 1 < len(state_t_ns) else None
            in_time[i] = nxt is None or r < nxt
    return lat[:-1], in_time[:-1]


def run(duration=60.0, warmup=3.0, domain=None, log=print):
    """Run the stack for ``warmup + duration`` seconds; return the two benchmarks' dicts."""
    from pendulum_bringup.processes import NodeProcess

    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench-rt-'))
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain or env.get('BENCH_ROS_DOMAIN_ID', 171))
    os.environ.update(env)  # NodeProcess children inherit it
    common = ['--params-file', str(PARAMS)]
    nodes = [
        NodeProcess('plant', 'pendulum_sim', 'plant', [*common, '-p', 'clock_mode:=realtime'],
                    tmp),
        NodeProcess('controller', 'pendulum_control', 'controller',
                    [*common, '-p', 'autostart:=true'], tmp),
        NodeProcess('recorder', 'pendulum_bag', 'recorder',
                    [*common, '-p', f'output:={tmp / "stack.mcap"}'], tmp),
    ]
    trace_path = tmp / 'plant_trace.npz'
    nodes[0].command = [sys.executable, str(ROOT / 'bench/traced_plant.py'), '--trace',
                        str(trace_path), *nodes[0].command[1:]]
    # The controller is a real-time task of the loop too: SCHED_FIFO just below the plant's
    # (config/golf.yaml: 50), where permitted (chrt; a launch file would do the same).
    if shutil.which('chrt') and subprocess.run(
            ['chrt', '-f', str(CONTROLLER_FIFO), 'true'], capture_output=True).returncode == 0:
        nodes[1].command = ['chrt', '-f', str(CONTROLLER_FIFO), *nodes[1].command]
    helpers = {}
    before = machine()
    for role in ('listen', 'echo', 'timer'):
        helpers[role] = subprocess.Popen(
            [sys.executable, str(ROOT / 'bench/bench_nodes.py'), role, '--out',
             str(tmp / f'{role}.npz')], env=env, stdout=subprocess.DEVNULL,
            stderr=open(tmp / f'{role}.log', 'w'))  # noqa: SIM115
    time.sleep(2.0)  # the listener and the echo first
    for n in nodes:
        n.start()
    log(f'  realtime stack running {warmup + duration:.0f} s (logs {tmp}) ...')
    time.sleep(warmup)
    pids = {n.name: n.process.pid for n in nodes}
    pids.update({k: p.pid for k, p in helpers.items()})
    cpu0 = {k: cpu_seconds(p) for k, p in pids.items()}
    t_start = time.time_ns()
    time.sleep(duration)
    t_end = time.time_ns()
    cpu = {k: round((cpu_seconds(p) - cpu0[k]) / duration, 3) for k, p in pids.items()}
    after = machine()
    for n in nodes:
        n.stop()
    for p in (helpers['timer'], helpers['echo'], helpers['listen']):
        p.send_signal(signal.SIGINT)
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            p.kill()
    lis = np.load(tmp / 'listen.npz')
    tim = np.load(tmp / 'timer.npz')

    def window(recv, *cols):
        m = (recv >= t_start) & (recv <= t_end)
        return [c[m] for c in (recv, *cols)]

    p_recv, p_stamp = window(lis['plant_recv_ns'], lis['plant_stamp_ns'])
    b_recv, b_stamp = window(lis['timer_recv_ns'], lis['timer_stamp_ns'])
    b_perf_stamp = tim['sent_stamp_ns']
    bm = (b_perf_stamp >= t_start) & (b_perf_stamp <= t_end)
    tick = {
        'controller_command': ' '.join(nodes[1].command[:4]),
        'duration_s': duration, 'period_ms': PERIOD * 1e3, 'cpu_share': cpu,
        'machine_before': before, 'machine_after': after,
        'plant': {'stamps': period_stats(p_stamp), 'received': period_stats(p_recv)},
        'baseline_timer': {'published': period_stats(tim['sent_perf_ns'][bm]),
                           'stamps': period_stats(b_stamp), 'received': period_stats(b_recv)},
    }
    loop = {'duration_s': duration, 'machine_before': before, 'machine_after': after}
    if trace_path.exists():
        tr = np.load(trace_path)
        m = (tr['stamp_ns'] >= t_start) & (tr['stamp_ns'] <= t_end)
        tick['plant']['published'] = period_stats(tr['pub_perf_ns'][m])
        lat = np.where(tr['cmd_perf_ns'][m] > 0, tr['cmd_perf_ns'][m] - tr['pub_perf_ns'][m],
                       np.nan)
        loop['plant'] = latency_stats(lat, tr['in_time'][m])
    # Seen from the listener (a third process): the command's receipt there minus the state's
    # stamp, and whether it came before the next state's stamp. Works with any plant.
    c_recv, c_key = window(lis['cmd_recv_ns'], lis['cmd_state_stamp_ns'])
    lat, ok = _answers(p_stamp, p_stamp, c_key, c_recv)
    loop['plant_seen_by_listener'] = latency_stats(lat, ok)
    lat, ok = _answers(tim['sent_stamp_ns'][bm], tim['sent_perf_ns'][bm], tim['echo_stamp_ns'],
                       tim['echo_perf_ns'])
    loop['baseline_echo_spin_once'] = latency_stats(lat, ok)
    recs = [ln for ln in (tmp / 'plant.log').read_text().splitlines()
            if 'SCHED_FIFO' in ln or 'affinity' in ln or 'fault' in ln]
    tick['plant_log'] = recs[:5]
    (tmp / 'result.json').write_text(json.dumps({'tick': tick, 'loop': loop}, indent=2))
    return tick, loop


def fmt_period(name, s):
    if 'mean_ms' not in s:
        return f'  {name:<34} (no data)'
    return (f"  {name:<34} {s['n']:>7} {s['mean_ms']:7.3f} {s['p50_ms']:7.3f} {s['p99_ms']:7.3f} "
            f"{s['p999_ms']:7.3f} {s['max_ms']:7.3f} {s['dev_p99_ms']:7.3f} "
            f"{s['late_share'] * 100:6.2f}% {s['overruns']:6d}")


def print_tick(tick, log=print):
    log(f"Benchmark 1 - tick (period {tick['period_ms']} ms, {tick['duration_s']:.0f} s, "
        f"load {tick['machine_before']['loadavg_1_5_15']} -> "
        f"{tick['machine_after']['loadavg_1_5_15']})")
    log(f"  {'series':<34} {'n':>7} {'mean':>7} {'p50':>7} {'p99':>7} {'p99.9':>7} {'max':>7} "
        f"{'dev99':>7} {'>+.15':>7} {'>=2T':>6}   [ms]")
    for key in ('published', 'stamps', 'received'):
        if key in tick['plant']:
            log(fmt_period(f'plant {key}', tick['plant'][key]))
    for key in ('published', 'stamps', 'received'):
        log(fmt_period(f'baseline rclpy timer {key}', tick['baseline_timer'][key]))
    log(f"  CPU share per process: {tick['cpu_share']}")
    for ln in tick.get('plant_log', []):
        log(f'  plant log: {ln.strip()[:110]}')


def print_loop(loop, log=print):
    log(f"Benchmark 2 - loop latency ({loop['duration_s']:.0f} s, load "
        f"{loop['machine_before']['loadavg_1_5_15']} -> {loop['machine_after']['loadavg_1_5_15']})")
    log(f"  {'series':<44} {'states':>7} {'p50':>7} {'p99':>7} {'max':>8} {'in time':>8}")
    for key, name in (('plant', 'plant loop: state published -> command taken'),
                      ('plant_seen_by_listener', 'plant, seen by a third process'),
                      ('baseline_echo_spin_once', 'baseline: rclpy timer <-> spin_once echo')):
        s = loop.get(key)
        if not s or 'p50_ms' not in s:
            continue
        log(f"  {name:<44} {s['n']:>7} {s['p50_ms']:7.3f} {s['p99_ms']:7.3f} "
            f"{s['max_ms']:8.3f} {s['in_time_share'] * 100:7.2f}%")


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=60.0, help='run time [s]')
    ap.add_argument('--out', default=None, help='JSON file to write')
    args = ap.parse_args(argv)
    tick, loop = run(args.duration)
    res = {'tick': tick, 'loop_latency': loop}

    def print_both(res):
        print_tick(res['tick'])
        print_loop(res['loop_latency'])
    return report(res, print_both, args.out)


if __name__ == '__main__':
    main()
