#!/bin/bash
# Runs a command with each line of its output prefixed by the epoch time (s), appended to LOG,
# and exits with the command's status: the input of tools/cycle_clock.py.
#
#   tools/timestamped.sh LOG COMMAND [ARG...]
#   e.g. tools/timestamped.sh ../runs/r.vibration.log target/release/tangle run \
#          pipelines/rigid1000_theta20.toml --out ../runs/r --only theta020.0_seed1/vibration
set -u
[ $# -ge 2 ] || { echo "usage: $0 LOG COMMAND [ARG...]" >&2; exit 2; }
log=$1
shift
"$@" 2>&1 | while IFS= read -r line; do
  printf '%s %s\n' "$(date +%s.%N | cut -c1-14)" "$line"
done >> "$log"
rc=${PIPESTATUS[0]}
printf '%s exit %s\n' "$(date +%s)" "$rc" >> "$log"
exit "$rc"
