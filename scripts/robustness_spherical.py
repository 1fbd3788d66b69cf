#!/usr/bin/env python3
"""Seeded spherical pendulum balancing from camera frames on an imperfect rig, in lockstep.

Every run is what a lockstep ROS run of ``config/spherical.yaml`` does, minus the transport,
with the nodes' own classes: :class:`pendulum_sim.core.hardware.SimulatedPlant` (with the
seed's :class:`Imperfections`) steps at the file's period; every camera period the tip of the
*true* pendulum is rendered by the camera's :class:`FastRenderer` (the file's camera,
noise included), found by the vision core's :func:`detect_marker`, mapped to the workspace by the
affine calibration of eq. (4) and handed to the controller core's
:class:`SphericalBalancer` (designed on the nominal model) once the camera latency has passed
in plant time; the balancer answers every encoder reading with the torques applied over the
next period. The calibration is fitted per run over the orchestrator's 5x5 grid as a rig would
fit it: the arm is commanded to each point through the nominal kinematics, and the camera sees
where the true arm and rod (the parameter mismatch) put the marker.

The start is the file's initial position plus a seeded perturbation of both pendulum angles
(N(0, 0.01 rad)). A run succeeds when the true pendulum stays within ``fall_angle`` of upright
for ``balance_s`` of plant time.

    bash tools/in_env.sh python scripts/robustness_spherical.py --runs 100 --seed 1 --jobs 2 \
        --out out/robustness_spherical.json [--ablate]

The extra actuation delay is one control period (5 ms at the file's period): ``SimulatedPlant``
delays by whole periods, and 1 ms would round to none.
"""

import argparse
import math
import pathlib
import sys
import time

import numpy as np
from pendulum_bringup.spherical_run import ORCHESTRATOR_DEFAULTS
from pendulum_control.core.spherical_lqg import (
    SphericalBalancer,
    SphericalLqgConfig,
    pendulum_deviation,
)
from pendulum_sim.core import spherical_scara as model
from pendulum_sim.core.camera import FastRenderer, camera_from_params
from pendulum_sim.core.hardware import SimulatedPlant
from pendulum_sim.core.models import make_params
from pendulum_vision.core.calibration import fit_affine
from pendulum_vision.core.detection import DetectorConfig, detect_marker
import yaml

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from robustness_common import (  # noqa: E402
    IMPERFECTIONS,
    add_arguments,
    case_fields,
    cases_to_run,
    imperfections,
    machine_info,
    mean_sd,
    plot_outcomes,
    print_failures,
    rate_cell,
    run_case_into,
    success_summary,
    write_report,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_PARAMS = ROOT / 'ros_ws/src/pendulum_bringup/config/spherical.yaml'
SETTLED = 0.01  # [rad] "settled": both deviations stay within this after the time reported


def load_setup(path):
    """Plant, camera, controller and orchestrator settings of a spherical parameter file."""
    doc = yaml.safe_load(pathlib.Path(path).read_text())
    section = lambda name: (doc.get(name) or {}).get('ros__parameters', {})  # noqa: E731
    plant, cam, ctrl = section('plant'), section('camera'), section('controller')
    return {
        'plant_parameter_set': plant.get('parameter_set', ''),
        'period': float(plant.get('period', 0.005)),
        'substeps': int(plant.get('substeps', 2)),
        'max_effort': float(plant.get('max_effort', 20.0)),
        'initial_position': [float(v) for v in plant.get('initial_position', model.THETA0)],
        'camera': {k: v for k, v in cam.items() if k != 'parameter_set'},
        'camera_parameter_set': cam.get('parameter_set', ''),
        'camera_rate': float(cam.get('rate', 200.0)),
        'camera_latency': float(cam.get('latency', 0.005)),
        'marker_radius': float(cam.get('marker_radius', 0.01)),
        'controller_parameter_set': ctrl.get('parameter_set', ''),
        'lqg': dict(ctrl.get('lqg', {})),
        'history': float(ctrl.get('history', 0.5)),
        'fall_angle': float(ctrl.get('fall_angle', 0.3)),
        'orchestrator': {**ORCHESTRATOR_DEFAULTS, **section('orchestrator')},
    }


def calibrate(setup, camera, renderer, detector, true_params):
    """Eq. (4) fitted as the rig would fit it: the arm is *commanded* to the grid points (joint
    angles from the nominal kinematics, pendulum upright) and the camera sees where the true
    arm puts the marker; with exact kinematics these are the orchestrator's points
    (:func:`pendulum_bringup.spherical_run.calibration_points`)."""
    from pendulum_vision.core.calibration import grid_points
    from scipy.optimize import least_squares
    nominal = make_params(model, setup['camera_parameter_set'])
    orch = setup['orchestrator']
    half = float(orch['grid_half_width'])
    tip0 = model.tip_position(model.THETA0, nominal)
    xy = grid_points(int(orch['grid_n']), (-half, half, -half, half)) + tip0[:2]

    def pose(q01):
        return np.array([q01[0], q01[1], *model.THETA0[2:]])
    uv, kept = [], []
    for i, target in enumerate(xy):
        q01 = least_squares(lambda q, goal: model.tip_position(pose(q), nominal)[:2] - goal,
                            model.THETA0[:2], args=(target,), xtol=1e-12).x
        seen = model.tip_position(pose(q01), true_params)
        d = detect_marker(renderer.render(seen, setup['marker_radius']), detector)
        if d.found:
            uv.append((d.u, d.v))
            kept.append(i)
    uv = np.array(uv)
    return fit_affine(uv[:, 0], uv[:, 1], xy[kept, 0], xy[kept, 1])


def run_balance(setup, fields, seed):
    """One balance from the seed's start with the imperfections ``fields``; a dict."""
    period = setup['period']
    rng = np.random.default_rng([seed, 7])  # the start and the camera's noise
    x0 = np.zeros(8)
    x0[:4] = setup['initial_position']
    x0[2:4] += rng.normal(0.0, 0.01, 2)
    hw = SimulatedPlant(model, make_params(model, setup['plant_parameter_set']), period,
                        setup['max_effort'], imperfections(fields, seed, delay=period), x0=x0,
                        substeps=setup['substeps'])
    camera = camera_from_params(setup['camera'])
    orch = setup['orchestrator']
    renderer = FastRenderer(camera, rng, camera.noise_sigma)
    detector = DetectorConfig()
    cal = calibrate(setup, camera, renderer, detector, hw.params)
    balancer = SphericalBalancer(make_params(model, setup['controller_parameter_set']), period,
                                 1.0 / setup['camera_rate'],
                                 SphericalLqgConfig.from_dict(setup['lqg']),
                                 history_s=setup['history'])
    frame_every = max(1, int(round(1.0 / (setup['camera_rate'] * period))))
    latency_ticks = int(math.ceil(setup['camera_latency'] / period - 1e-9))
    in_flight = []            # (tick due, stamp, xy) of frames not yet delivered
    ticks = int(round(float(orch['balance_s']) / period))
    worst, last_unsettled, lost_frames, dev_settled = 0.0, 0.0, 0, []
    failure = ''
    for k in range(ticks + 1):
        r = hw.read()
        dev = pendulum_deviation(hw.x[:4])
        worst = max(worst, abs(dev[0]), abs(dev[1]))
        if max(abs(dev[0]), abs(dev[1])) > SETTLED:
            last_unsettled = r.time
        if r.time >= float(orch['settle_s']):
            dev_settled.append(dev)
        if worst > setup['fall_angle'] or not np.all(np.isfinite(hw.x)):
            failure = f'fell at {r.time:.2f} s'
            break
        if k == ticks:
            break
        if k % frame_every == 0:
            tip = model.tip_position(hw.x[:4], hw.params)
            d = detect_marker(renderer.render(tip, setup['marker_radius']), detector)
            if d.found:
                in_flight.append((k + latency_ticks, r.time, cal.to_workspace(d.u, d.v)))
            else:
                lost_frames += 1
        while in_flight and in_flight[0][0] <= k:
            _, stamp, tip_xy = in_flight.pop(0)
            balancer.tip(stamp, tuple(float(c) for c in np.ravel(tip_xy)))
        u = balancer.step(r.time, (r.position[0], r.position[1]))
        hw.write(u)
        hw.advance()
    dev_settled = np.array(dev_settled).reshape(-1, 2)
    out = {
        'seed': seed, 'success': not failure, 'balanced_s': hw.t,
        'max_deviation_rad': worst,
        'settle_time_s': last_unsettled if not failure else None,
        'rms_deviation_after_settle_rad': (float(np.sqrt(np.mean(dev_settled ** 2)))
                                           if len(dev_settled) else None),
        'calibration_rms_m': float(cal.rms), 'lost_frames': lost_frames,
        'tip_measurements_applied': balancer.observer.tip_applied,
        'dropped_commands': hw.dropped,
    }
    if failure:
        out['failure'] = failure
    return out


def _work(task):
    return run_balance(*task)


def table(cases):
    head = (f'{"case":<20} {"ok/runs":>8} {"rate":>6} {"95% CI":>13} {"settle [s]":>11} '
            f'{"max dev [mrad]":>15} {"rms dev [mrad]":>15}')
    lines = [head, '-' * len(head)]
    for name, s in cases.items():
        lines.append(f'{name:<20} {rate_cell(s)} {mean_sd(s["settle_time_s"]):>11} '
                     f'{mean_sd(s["max_deviation_mrad"], 1):>15} '
                     f'{mean_sd(s["rms_deviation_mrad"], 2):>15}')
    return '\n'.join(lines)


def summarise(runs):
    from pendulum_control.core.monte_carlo import spread
    s = success_summary(runs, 'settle_time_s')
    ok = [r for r in runs if r['success']]
    s['max_deviation_mrad'] = spread(1e3 * r['max_deviation_rad'] for r in ok)
    s['rms_deviation_mrad'] = spread(1e3 * r['rms_deviation_after_settle_rad'] for r in ok)
    s['calibration_rms_mm'] = spread(1e3 * r['calibration_rms_m'] for r in runs)
    return s


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    add_arguments(p, DEFAULT_PARAMS)
    args = p.parse_args(argv)
    if args.runs < 1 or args.jobs < 1:
        p.error('--runs and --jobs must be >= 1')
    setup = load_setup(args.params)
    seeds = list(range(args.seed, args.seed + args.runs))
    cases = cases_to_run(args)
    started = time.time()
    report = {'script': 'scripts/robustness_spherical.py', 'params_file': str(args.params),
              'setup': setup, 'imperfections': dict(IMPERFECTIONS, actuation_delay=setup['period']),
              'seeds': [seeds[0], seeds[-1]], 'settled_rad': SETTLED, 'machine': machine_info(),
              'cases': {}, 'runs': {}}
    for case in cases:
        run_case_into(report, case, _work, [(setup, case_fields(case), s) for s in seeds],
                      args.jobs, summarise)
    report['wall_time_s'] = time.time() - started
    print(table(report['cases']))
    print_failures(report, seeds, args.jobs)
    if args.out:
        write_report(args.out, report)
    if args.figure:
        plot_outcomes(report, 'settle_time_s', 'time to settle within 10 mrad [s]',
                      f'Spherical balance by camera, imperfect rig, '
                      f'{setup["orchestrator"]["balance_s"]:g} s (x: fell)', args.figure)
    return 0


if __name__ == '__main__':
    sys.exit(main())
