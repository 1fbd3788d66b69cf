"""``bag``: offline tools for recordings (info, export, plot, salvage).

Errors are one line on stderr (``bag: error: <file>: <what>``) with exit code 1; no traceback
for a damaged or foreign file. The tools use only :mod:`pendulum_bag.core` (no rclpy).
"""

import argparse
import sys

from .core.errors import BagError


def _info(args):
    from .core.info import bag_info, format_info
    print(format_info(bag_info(args.file)))


def _export(args):
    from .core.export import export_csv
    result = export_csv(args.file, args.out, topics=args.topics)
    for topic, (path, rows) in sorted(result.items()):
        print(f'{topic}: {rows} rows -> {path}')


def _plot(args):
    from .core.plot import plot_joint_states
    for path in plot_joint_states(args.file, args.out, topics=args.topics):
        print(path)


def _salvage(args):
    from .core.salvage import salvage
    result = salvage(args.file, args.out, overwrite=args.force)
    state = 'file was complete' if result.complete else f'stopped at: {result.error}'
    print(f'recovered {result.recovered} messages ({result.skipped} skipped; {state}) '
          f'-> {result.output}')


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bag``.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(prog='bag', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('info', help='topics, types, counts, rates, duration')
    p.add_argument('file')
    p.set_defaults(func=_info)
    p = sub.add_parser('export', help='CSV per topic, fields flattened')
    p.add_argument('file')
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--topics', nargs='+', help='only these topics')
    p.set_defaults(func=_export)
    p = sub.add_parser('plot', help='PNG of JointState positions and velocities vs time')
    p.add_argument('file')
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--topics', nargs='+', help='only these topics')
    p.set_defaults(func=_plot)
    p = sub.add_parser('salvage', help='rewrite the complete chunks of a damaged file')
    p.add_argument('file')
    p.add_argument('--out', required=True, help='the new .mcap file')
    p.add_argument('--force', action='store_true', help='overwrite --out if it exists')
    p.set_defaults(func=_salvage)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``bag``; returns the exit code (0, 1 on a handled error, 2 on usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except BagError as exc:
        print(f'bag: error: {exc}', file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:  # unwritable --out, existing file, ...
        name = getattr(exc, 'filename', None)
        text = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        print(f'bag: error: {name + ": " if name else ""}{text}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())
