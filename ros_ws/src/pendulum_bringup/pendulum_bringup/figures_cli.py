"""``ros2 run pendulum_bringup figures golf BAG.mcap --out DIR``: the figures from a bag."""

import argparse
import sys

from pendulum_bag.core.errors import BagError

from pendulum_bringup.golf_data import GolfData

DRAWERS = {'golf': GolfData}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='figures',
                                     description="Draw an experiment's figures from a recording.")
    parser.add_argument('experiment', choices=sorted(DRAWERS))
    parser.add_argument('recording', help='an MCAP file recorded during the experiment')
    parser.add_argument('--out', required=True, metavar='DIR', help='directory for the PNG files')
    args = parser.parse_args(argv)
    try:
        data = DRAWERS[args.experiment].from_recording(args.recording)
    except BagError as exc:
        print(f'figures: error: {exc}', file=sys.stderr)
        return 1
    if not data.t:
        print(f'figures: error: {args.recording}: no /joint_states messages', file=sys.stderr)
        return 1
    for path in data.figures(args.out):
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
