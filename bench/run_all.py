"""Run the six benchmarks and write their figures to one JSON file.

Usage: python bench/run_all.py [--out docs/benchmarks.json] [--runs 3] [--quick]
(``make bench`` runs it in the stack's environment; about 8 minutes.)

1. tick and 2. loop latency share the realtime golf experiment (distributed, then composed),
measured from its recording
beside the naive rclpy pair (bench/realtime_recorded.py);
3. throughput (bench_throughput.py); 4. recording (bench_recording.py); 5. vision
(bench_vision.py); 6. lossless lockstep recording (bench_lockstep_recording.py). Each table
shows its baseline, measured in the same run. Every figure
carries the load average of the machine (a shared 2-core box) when it was taken.
"""

import argparse
import json
import os
import pathlib
import platform
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import bench_lockstep_recording  # noqa: E402
import bench_recording  # noqa: E402
import bench_throughput  # noqa: E402
import bench_vision  # noqa: E402
import realtime_recorded  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--out', default='docs/benchmarks.json')
    ap.add_argument('--runs', type=int, default=3, help='realtime golf experiments')
    ap.add_argument('--quick', action='store_true', help='short runs (a smoke test)')
    args = ap.parse_args(argv)
    t0 = time.time()
    res = {'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
           'machine': {'cores': os.cpu_count(), 'platform': platform.platform(),
                       'cpu': _cpu_model(), 'python': platform.python_version(),
                       'loadavg_at_start': [round(v, 2) for v in os.getloadavg()]}}
    print(f"machine: {res['machine']}")
    res['realtime_recorded'] = realtime_recorded.main(
        ['--runs', '1' if args.quick else str(args.runs)])
    res['realtime_recorded_composed'] = realtime_recorded.main(
        ['--runs', '1' if args.quick else str(args.runs), '--composed'])
    res['throughput'] = bench_throughput.main(
        ['--sim-seconds', '3' if args.quick else '7', '--repeats', '1' if args.quick else '2'])
    res['recording'] = bench_recording.main(
        ['--seconds', '2' if args.quick else '10'])
    res['vision'] = bench_vision.main(['--frames', '200' if args.quick else '1000'])
    res['lockstep_recording'] = bench_lockstep_recording.main(
        ['--ticks', '1000' if args.quick else '3000', '--repeats', '1' if args.quick else '3'])
    res['machine']['loadavg_at_end'] = [round(v, 2) for v in os.getloadavg()]
    res['wall_seconds'] = round(time.time() - t0, 1)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2) + '\n')
    print(f'wrote {out} ({res["wall_seconds"]:.0f} s)')
    return res


def _cpu_model():
    try:
        for line in pathlib.Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == '__main__':
    main()
