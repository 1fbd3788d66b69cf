"""Benchmark 3: throughput: a lockstep golf shot through the stack, and the loop without ROS.

Usage: python bench/bench_throughput.py [--repeats 2] [--sim-seconds 7] [--batch 20000]
[--out result.json]

* lockstep through the stack: ``experiment golf --clock lockstep --record X.mcap`` as a user
  runs it (plant, controller, recorder, orchestrator), distributed and ``--composed``,
  alternated, on a private domain; the plant time over the goal per wall second from the
  summary's ``timing`` (start-up excluded), and what the recording lost (must be nothing).
* the offline closed loop: the same shot without ROS
  (``pendulum_control.core.golf_sim.simulate_golf``, one process: the loop the nodes share,
  ``core.loop.run_closed_loop`` with the plant node's ``SimulatedPlant`` and ball and the
  controller node's ``GolfController``), best of the repeats.
* core: pendulum-steps (one RK4 step of one pendulum) per second of the numpy model as written
  (``integrate.rk4_step(furuta.dynamics)``, the baseline), of the scalar form the plant uses, and
  of the vectorised batch (``core/batch.py``) in one process and in one process per core.
"""

import argparse
import json
import multiprocessing
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

from bench_common import loadavg, report
import numpy as np
from pendulum_sim.core import furuta
from pendulum_sim.core.batch import coefficients, furuta_rk4_batch, furuta_rk4_scalar
from pendulum_sim.core.integrate import rk4_step

ROOT = pathlib.Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'ros_ws/src/pendulum_bringup/config/golf.yaml'
DT = 0.0015


def lockstep_experiment(composed: bool, tmp: pathlib.Path, domain: int) -> dict:
    """One recorded lockstep golf shot through the stack, as a user runs it.

    ``experiment golf --clock lockstep --record X.mcap --summary S.json --quiet`` (plus
    ``--composed``): the summary's ``timing`` gives the plant time over the goal against the wall
    time it took (processes and discovery excluded); the recording must have lost nothing.
    """
    from pendulum_bag.core.info import bag_info
    tag = 'composed' if composed else 'distributed'
    bag, summary = tmp / f'{tag}_{time.monotonic_ns()}.mcap', tmp / f'{tag}.json'
    cmd = ['experiment', 'golf', '--clock', 'lockstep', '--record', str(bag),
           '--summary', str(summary), '--quiet', *(['--composed'] if composed else [])]
    load0 = loadavg()
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    if done.returncode != 0 or not summary.exists():
        return {'mode': tag, 'error': f'exit {done.returncode}: {done.stderr.strip()[-300:]}'}
    s = json.loads(summary.read_text())
    lost = {t: i.lost for t, i in bag_info(bag).topics.items() if i.lost}
    timing = s['timing']
    return {'mode': tag, 'success': s['success'], 'realtime_factor': timing['real_time_factor'],
            'sim_seconds': timing['simulated_s'], 'wall_seconds': timing['simulated_over_wall_s'],
            'recorded_lost': lost, 'loadavg_before': load0, 'loadavg_after': loadavg()}


def lockstep_through_stack(repeats: int) -> dict:
    """Distributed and composed lockstep shots, alternated; the median factor of each."""
    domain = int(os.environ.get('BENCH_ROS_DOMAIN_ID', 172))
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench-lockstep-'))
    runs = []
    for _ in range(repeats):
        for composed in (False, True):
            runs.append(lockstep_experiment(composed, tmp, domain))
    out = {'runs': runs, 'logs': str(tmp)}
    for mode in ('distributed', 'composed'):
        factors = [r['realtime_factor'] for r in runs
                   if r['mode'] == mode and r.get('success') and r.get('realtime_factor')]
        out[mode] = statistics.median(factors) if factors else None
    return out


def offline_closed_loop(sim_seconds):
    from pendulum_control.core.golf import GolfConfig
    from pendulum_control.core.golf_sim import simulate_golf
    p = furuta.FurutaParams()
    t0 = time.perf_counter()
    simulate_golf(p, GolfConfig(), dt=DT, t_max=sim_seconds)
    wall = time.perf_counter() - t0
    return {'sim_seconds': sim_seconds, 'wall_seconds': wall, 'realtime_factor': sim_seconds / wall}


def _rate(fn, min_time=0.5):
    n, t = 0, 0.0
    reps = 1
    while t < min_time:
        t0 = time.perf_counter()
        done = fn(reps)
        t += time.perf_counter() - t0
        n += done
        reps *= 2
    return n / t


def core_numpy(reps):
    p, x, u = furuta.FurutaParams(), np.array([0.0, 3.0, 0.0, 1.0]), np.array([1.0])
    for _ in range(reps * 200):
        x = rk4_step(furuta.dynamics, 0.0, x, u, DT, p)
    return reps * 200


def core_scalar(reps):
    p = furuta.FurutaParams()
    k = coefficients(p)
    x = (0.0, 3.0, 0.0, 1.0)
    for _ in range(reps * 200):
        x = furuta_rk4_scalar(x, 1.0, DT, p, k=k)
    return reps * 200


def _batch_worker(args):
    n, steps = args
    rng = np.random.default_rng(0)
    x = np.column_stack([np.zeros(n), rng.uniform(2.5, 3.5, n), np.zeros(n), np.zeros(n)])
    t0 = time.perf_counter()
    furuta_rk4_batch(x, 1.0, DT, furuta.FurutaParams(), steps=steps)
    return n * steps, time.perf_counter() - t0


def core_batch(n, steps, workers=1):
    if workers == 1:
        done, wall = _batch_worker((n, steps))
        return done / wall
    with multiprocessing.get_context('fork').Pool(workers) as pool:
        pool.map(_batch_worker, [(1000, 2)] * workers)  # warm the workers
        t0 = time.perf_counter()
        res = pool.map(_batch_worker, [(n, steps)] * workers)
        wall = time.perf_counter() - t0
    return sum(r[0] for r in res) / wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--sim-seconds', type=float, default=7.0, help='offline loop [s]')
    ap.add_argument('--repeats', type=int, default=2, help='runs of each lockstep mode')
    ap.add_argument('--batch', type=int, default=20000)
    ap.add_argument('--steps', type=int, default=100)
    ap.add_argument('--out', default=None)
    ap.add_argument('--skip-ros', action='store_true')
    args = ap.parse_args(argv)
    res = {'machine': {'cores': os.cpu_count(), 'python': sys.version.split()[0],
                       'numpy': np.__version__}}
    if not args.skip_ros:
        res['lockstep_stack'] = lockstep_through_stack(args.repeats)
    loops = [offline_closed_loop(args.sim_seconds) for _ in range(args.repeats)]
    res['offline_closed_loop'] = min(loops, key=lambda r: r['wall_seconds'])
    res['offline_closed_loop']['runs'] = [round(r['realtime_factor'], 2) for r in loops]
    res['loadavg_core'] = loadavg()
    res['core_steps_per_s'] = {
        'numpy_model_baseline': _rate(core_numpy),
        'scalar': _rate(core_scalar),
        f'batch_{args.batch}_1_process': core_batch(args.batch, args.steps),
        f'batch_{args.batch}_{os.cpu_count()}_processes': core_batch(
            args.batch, args.steps, os.cpu_count()),
    }
    return report(res, print_result, args.out)


def print_result(res, log=print):
    log('Benchmark 3 - throughput')
    ls = res.get('lockstep_stack')
    if ls:
        log('  lockstep golf through the stack, recorded (x real time, plant time over the goal):')
        for r in ls['runs']:
            if 'error' in r:
                log(f"    {r['mode']:<12} {r['error']}")
            else:
                shot = 'ok' if r['success'] else 'FAILED'
                log(f"    {r['mode']:<12} {r['realtime_factor']:6.2f} x ({r['sim_seconds']:.2f} "
                    f"sim s in {r['wall_seconds']:.2f} s), shot {shot}, "
                    f"lost {r['recorded_lost'] or 0}, load {r['loadavg_before']}")
        log(f"    median: distributed {ls['distributed']} x, composed {ls['composed']} x")
    b = res['offline_closed_loop']
    log(f"  the same shot on the offline closed loop (no ROS): {b['realtime_factor']:6.2f} x "
        f"real time (best of {b['runs']})")
    log(f"  core pendulum-steps/s (load {res['loadavg_core']}):")
    for k, v in res['core_steps_per_s'].items():
        log(f'    {k:<36} {v:12.0f}')


if __name__ == '__main__':
    main()
