"""python -m dcm_walking.bag {info,recover} -- like `ros2 bag info`, plus crash recovery."""
from __future__ import annotations

import argparse
import json
import sys

from .recover import format_info, inspect, recover


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog='python -m dcm_walking.bag',
        description='Inspect and recover dcm_walking rosbag2 MCAP bags (also ones cut short by '
                    'SIGKILL or a power cut). Pure Python: no ROS installation needed.')
    sub = ap.add_subparsers(dest='cmd', required=True, metavar='{info,recover}')

    pi = sub.add_parser(
        'info', help='duration, message count per topic, truncated or not',
        description='Print bag information like `ros2 bag info`: files, size, duration, start/end, '
                    'message count and type per topic, and whether the bag is complete or was cut '
                    'short (no MCAP footer) / has chunks failing their CRC. The whole file is '
                    'scanned and every chunk CRC-checked, so counts are the intact messages.')
    pi.add_argument('bag', metavar='BAG', help='bag directory (or a single .mcap file)')
    pi.add_argument('--json', action='store_true', help='print the report as JSON')

    pr = sub.add_parser(
        'recover', help='rewrite the intact part of a cut-short bag as a complete bag',
        description='Read what is intact in BAG (a truncated file without footer/summary, possibly '
                    'a partial last chunk; chunks failing their CRC are dropped), report it, and '
                    'write a complete, finalized copy (MCAP with summary + final metadata.yaml) '
                    'readable by ros2 bag, rosbags, mcap and Foxglove. BAG is never modified.')
    pr.add_argument('bag', metavar='BAG', help='bag directory (or a single .mcap file)')
    pr.add_argument('--out', metavar='DIR', default=None,
                    help='output bag directory (default: <BAG>_recovered)')
    pr.add_argument('--force', action='store_true', help='replace DIR if it exists')
    pr.add_argument('--compression', choices=['zstd', 'lz4', 'none'], default='zstd',
                    help='chunk compression of the copy (default: zstd)')
    pr.add_argument('--json', action='store_true', help='print the report as JSON')

    a = ap.parse_args(argv)
    try:
        if a.cmd == 'info':
            rep = inspect(a.bag)
        else:
            rep = recover(a.bag, a.out, overwrite=a.force, compression=a.compression)
    except (FileNotFoundError, FileExistsError, ValueError) as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(rep.to_dict(), indent=2, sort_keys=True))
    else:
        print(format_info(rep))
    return 0


if __name__ == '__main__':
    sys.exit(main())
