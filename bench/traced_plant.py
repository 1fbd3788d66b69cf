"""The plant executable with the realtime loop's per-tick trace on (bench/realtime_stack.py).

Usage: python bench/traced_plant.py --trace plant_trace.npz --ros-args [ros arguments]

Exactly ``ros2 run pendulum_sim plant`` otherwise; the trace (see ``pendulum_sim.tick_trace``)
is written when the loop ends.
"""

import argparse
import functools
import sys

from pendulum_common.node_main import run_node
from pendulum_sim.plant_node import PlantNode, autostart


def main(argv=None):
    argv = sys.argv if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trace', required=True, help='.npz file of the trace')
    args, ros_args = ap.parse_known_args(argv[1:])
    make = functools.partial(PlantNode, tick_trace=args.trace)
    return run_node('plant', make, [argv[0], *ros_args], start=autostart)


if __name__ == '__main__':
    sys.exit(main())
