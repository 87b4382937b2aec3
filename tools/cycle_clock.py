#!/usr/bin/env python3
"""Cycle clock of a vibration run from its timestamped progress log.

Each log line is `<epoch seconds> <tangle's line>`, as written by piping `tangle run ... --only
<chain>/vibration` through a timestamper (tools/timestamped.sh; see
docs/accuracy/rigid1000_theta20_segments_run.txt). Prints, per window of cycles, the wall
seconds per cycle, and the whole run's figure. A run that was stopped and resumed (a `from
cycle N` line after the first) is timed while it ran: the time it stood still is left out and
reported, and the cycles it stepped again from its last checkpoint are counted as work done.

    tools/cycle_clock.py LOG [--window 50]
"""

import argparse
import re
import sys

PROGRESS = re.compile(r"^(\d+(?:\.\d+)?) .*vibration: cycle (\d+)/(\d+)")
RESUME = re.compile(r"^(\d+(?:\.\d+)?) .*vibration: from cycle (\d+) ")


def read(path):
    """The log's runs: per start or resume, its (cycle, epoch seconds) points in order, the
    first being where it started."""
    runs = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = RESUME.match(line)
            if m:
                runs.append([(int(m.group(2)), float(m.group(1)))])
                continue
            m = PROGRESS.match(line)
            if m:
                point = (int(m.group(2)), float(m.group(1)))
                if not runs:
                    runs.append([])
                runs[-1].append(point)
    return [r for r in runs if len(r) >= 2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--window", type=int, default=50, help="cycles per row (default 50)")
    args = ap.parse_args()
    runs = read(args.log)
    if not runs:
        sys.exit(f"{args.log}: fewer than two progress lines with a timestamp")
    print("# from cycle    to cycle   wall s   s per cycle")
    running, stepped, still = 0.0, 0, 0.0
    for k, points in enumerate(runs):
        if k > 0:
            gap = points[0][1] - runs[k - 1][-1][1]
            redone = runs[k - 1][-1][0] - points[0][0]
            still += gap
            print(f"# stopped after cycle {runs[k - 1][-1][0]}, resumed from cycle {points[0][0]} "
                  f"{gap:.0f} s later ({max(redone, 0)} cycles stepped again)")
        start = points[0]
        for p in points[1:]:
            if p[0] - start[0] >= args.window or p is points[-1]:
                if p[0] > start[0]:
                    dt = p[1] - start[1]
                    print(f"{start[0]:12d} {p[0]:11d} {dt:8.0f} {dt / (p[0] - start[0]):13.2f}")
                start = p
        running += points[-1][1] - points[0][1]
        stepped += points[-1][0] - points[0][0]
    first, last = runs[0][0][0], runs[-1][-1][0]
    if stepped <= 0:
        sys.exit(f"{args.log}: no cycle was stepped")
    print(f"# cycles {first} to {last}: {running:.0f} s running ({stepped} cycles stepped), "
          f"{running / stepped:.2f} s per cycle stepped; {still:.0f} s stopped")


if __name__ == "__main__":
    main()
