"""Benchmark 3: throughput: a lockstep golf shot through ROS, and the core model without ROS.

Usage: python bench/bench_throughput.py [--sim-seconds 7] [--batch 20000] [--out result.json]

* lockstep: plant (``clock_mode:=lockstep``) and controller (``autostart:=true``) as processes
  with config/golf.yaml on a private domain; simulated seconds per wall second from the plant's
  ``~/status`` tick counter, from the first tick until ``--sim-seconds`` of plant time (the
  swing to the impact at ~6.3 s). Baseline in the same run: the same closed loop without ROS
  (``pendulum_control.core.golf_sim.simulate_golf``, one process: the loop the nodes share,
  ``core.loop.run_closed_loop`` with the plant node's ``SimulatedPlant`` and ball and the
  controller node's ``GolfController``).
* core: pendulum-steps (one RK4 step of one pendulum) per second of the numpy model as written
  (``integrate.rk4_step(furuta.dynamics)``, the baseline), of the scalar form the plant uses, and
  of the vectorised batch (``core/batch.py``) in one process and in one process per core.
"""

import argparse
import multiprocessing
import os
import pathlib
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


def lockstep_shot(sim_seconds, timeout=120.0, domain=None):
    from pendulum_bringup.processes import NodeProcess
    from pendulum_msgs.msg import PlantStatus
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    os.environ['ROS_DOMAIN_ID'] = str(domain or os.environ.get('BENCH_ROS_DOMAIN_ID', 172))
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench-lockstep-'))
    common = ['--params-file', str(PARAMS)]
    nodes = [NodeProcess('plant', 'pendulum_sim', 'plant',
                         [*common, '-p', 'clock_mode:=lockstep', '-p', 'status_rate:=20.0'], tmp),
             NodeProcess('controller', 'pendulum_control', 'controller',
                         [*common, '-p', 'autostart:=true'], tmp)]
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_lockstep', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    samples = []
    node.create_subscription(PlantStatus, '/plant/status',
                             lambda m: samples.append((time.perf_counter(), m.ticks)), 10)
    load0 = loadavg()
    target = int(round(sim_seconds / DT))
    for n in nodes:
        n.start()
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < timeout:
            ex.spin_once(timeout_sec=0.05)
            if samples and samples[-1][1] >= target:
                break
    finally:
        for n in nodes:
            n.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    moving = [(t, k) for t, k in samples if k > 0]
    if len(moving) < 2:
        return {'error': 'the plant did not step', 'logs': str(tmp)}
    (ta, ka), (tb, kb) = moving[0], moving[-1]
    sim = (kb - ka) * DT
    wall = tb - ta
    return {'sim_seconds': sim, 'wall_seconds': wall, 'realtime_factor': sim / wall,
            'wall_per_tick_ms': wall / (kb - ka) * 1e3, 'reached_target': kb >= target,
            'loadavg_before': load0, 'loadavg_after': loadavg(), 'logs': str(tmp)}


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
    ap.add_argument('--sim-seconds', type=float, default=7.0)
    ap.add_argument('--batch', type=int, default=20000)
    ap.add_argument('--steps', type=int, default=100)
    ap.add_argument('--out', default=None)
    ap.add_argument('--skip-ros', action='store_true')
    args = ap.parse_args(argv)
    res = {'machine': {'cores': os.cpu_count(), 'python': sys.version.split()[0],
                       'numpy': np.__version__}}
    if not args.skip_ros:
        res['lockstep_ros'] = lockstep_shot(args.sim_seconds)
    res['offline_closed_loop_baseline'] = offline_closed_loop(args.sim_seconds)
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
    ls = res.get('lockstep_ros')
    if ls:
        if 'error' in ls:
            log(f"  lockstep golf through ROS: {ls['error']} (logs {ls['logs']})")
        else:
            log(f"  lockstep golf through ROS        {ls['realtime_factor']:7.2f} x real time "
                f"({ls['sim_seconds']:.2f} sim s in {ls['wall_seconds']:.2f} s, "
                f"{ls['wall_per_tick_ms']:.3f} ms/tick, load {ls['loadavg_before']} -> "
                f"{ls['loadavg_after']})")
    b = res['offline_closed_loop_baseline']
    log(f"  baseline: same loop without ROS  {b['realtime_factor']:7.2f} x real time")
    log(f"  core pendulum-steps/s (load {res['loadavg_core']}):")
    for k, v in res['core_steps_per_s'].items():
        log(f'    {k:<36} {v:12.0f}')


if __name__ == '__main__':
    main()
