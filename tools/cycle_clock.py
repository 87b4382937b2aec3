#!/usr/bin/env python3
"""Cycle clock of a vibration run from its timestamped progress log.

Each log line is `<epoch seconds> <tangle's line>`, as written by piping `tangle run ... --only
<chain>/vibration` through a timestamper (see docs/accuracy/rigid1000_theta20_segments_run.txt).
Prints, per window of cycles, the wall seconds per cycle, and the whole run's figure.

    tools/cycle_clock.py LOG [--window 50]
"""

import argparse
import re
import sys

LINE = re.compile(r"^(\d+(?:\.\d+)?) .*vibration: cycle (\d+)/(\d+)")


def read(path):
    """(cycle, epoch seconds) of every progress line, in order."""
    points = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = LINE.match(line)
            if m:
                points.append((int(m.group(2)), float(m.group(1))))
    return points


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--window", type=int, default=50, help="cycles per row (default 50)")
    args = ap.parse_args()
    points = read(args.log)
    if len(points) < 2:
        sys.exit(f"{args.log}: fewer than two progress lines with a timestamp")
    print(f"# from cycle    to cycle   wall s   s per cycle")
    start = points[0]
    for p in points[1:]:
        if p[0] - start[0] >= args.window or p is points[-1]:
            if p[0] > start[0]:
                dt = p[1] - start[1]
                print(f"{start[0]:12d} {p[0]:11d} {dt:8.0f} {dt / (p[0] - start[0]):13.2f}")
            start = p
    first, last = points[0], points[-1]
    total = last[1] - first[1]
    print(f"# cycles {first[0]} to {last[0]}: {total:.0f} s, {total / (last[0] - first[0]):.2f} s per cycle")


if __name__ == "__main__":
    main()
