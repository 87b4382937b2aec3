#!/bin/bash
# A queue of single jobs (`tangle run PIPELINE --out OUT --only JOB`) worked through by one or
# more lanes, for grids whose order matters more than `tangle run`'s own (issue 23's
# quasi-static check before the main grid's other N, say):
#
#   tools/job_queue.sh QUEUE LOG [AFTER_PID]
#
# QUEUE is a text file, one job a line: `PIPELINE_FILE OUT_FOLDER JOB_ID` (paths without
# spaces). Each lane takes the first line (lanes share the file through flock on QUEUE.lock),
# runs it on one thread at nice 19 (so a build or a test run on the machine comes first), and
# appends its output to LOG; with AFTER_PID it starts once that process has ended. A job of a
# pipeline named reproduce_speed_*, reproduce_adaptive or reproduce_flexible_vibration first
# gets the main run's beds linked in (tools/link_beds.sh, from the folder beside OUT named
# reproduce: the pluviations, and the vibration states the pull checks start from).
#
# A job `CHAIN/vibration@N` runs that chain's vibration only until its state after N cycles is
# stored, then stops it with SIGTERM (checkpointed; the plain job later goes on from there):
# on a machine that does not keep its disk, a session vibrates only as far as its pulls need.
# A job `CHAIN/pull_NX@rest` runs that pull only until its u/L = 0 snapshot (the bed at rest,
# rods in, side walls off) is stored (2-12 min at 100 staples): ⟨T⟩ at rest after N cycles
# without the pull.
# Jobs whose measurement the reproduction's digests hold are left out unless a job still to run
# needs their states (`tangle run --digests`; JOB_QUEUE_DIGESTS, default
# docs/reproduction/digests, a folder that is not there: none) — except a pluviation and a
# `vibration@N`, which run whatever the digests hold: minutes each, and their states are what
# the check pipelines' pulls link (tools/link_beds.sh) even when every pull of the main chain
# is measured already, which `tangle run` cannot know.
#
# A job that fails goes to the back of the queue, at most 3 tries (counted in QUEUE.tries),
# after a pause of JOB_QUEUE_RETRY_S seconds (60). A job that is not ready (exit 4: its input
# is still being computed, or another lane holds it) goes back second in line, no try
# counted, so it keeps its place in the order. A job stopped by a signal goes back to the
# front and ends its lane, so
#   pkill -TERM -f 'tangle-queue run'
# stops every lane with its checkpoints saved; start the lanes again to go on. Each lane notes
# the job it is running in QUEUE.running/PID; a lane starting finds those of lanes that died
# without a word (SIGKILL, a session's end, a reboot) and puts their jobs back in front, so
# none is lost. The binary is a copy of target/release/tangle made once, beside the queue
# (tangle-queue), so a rebuild does not change it under a running grid; delete it to take a
# new build.
#
#   tools/reproduce_queue.sh ../runs > ../runs/queue.txt     # the reproduction's order
#   nohup tools/job_queue.sh ../runs/queue.txt ../runs/lane1.log &
#   nohup tools/job_queue.sh ../runs/queue.txt ../runs/lane2.log &
set -u
JOB_QUEUE_DIGESTS=${JOB_QUEUE_DIGESTS-docs/reproduction/digests}
[ $# -ge 2 ] || { echo "usage: $0 QUEUE LOG [AFTER_PID]" >&2; exit 2; }
queue=$(realpath "$1")
log=$(realpath -m "$2")
repo=$(cd "$(dirname "$0")/.." && pwd)
[ -f "$queue" ] || { echo "job_queue: $queue: no such queue file" >&2; exit 2; }
bin=$(dirname "$queue")/tangle-queue
if [ ! -x "$bin" ]; then
  (cd "$repo" && make build >/dev/null) && cp "$repo/target/release/tangle" "$bin" || exit 1
fi
if [ $# -ge 3 ]; then while kill -0 "$3" 2>/dev/null; do sleep 20; done; fi
locked() { flock "$queue.lock" bash -c "$1"; }
running=$queue.running
mkdir -p "$running"
# A noted job whose lane is gone (its PID dead, or reused by something that is not a lane).
orphans() {
  for f in "$running"/*; do
    [ -f "$f" ] || continue
    p=$(basename "$f")
    if ! grep -qs job_queue.sh "/proc/$p/cmdline"; then
      { cat "$f"; cat "$queue"; } > "$queue.tmp" && mv "$queue.tmp" "$queue"
      rm -f "$f"
    fi
  done
}
export -f orphans; export queue running
locked orphans
cd "$repo"
while true; do
  line=$(locked "l=\$(head -n 1 '$queue'); [ -n \"\$l\" ] && sed -i 1d '$queue' && echo \"\$l\" > '$running/$$'; echo \"\$l\"")
  [ -z "$line" ] && { echo "== $(date -u +%FT%TZ) queue empty" >> "$log"; exit 0; }
  read -r pipe out job <<< "$line"
  case "$(basename "$pipe")" in
    reproduce_speed_*)
      bash tools/link_beds.sh "$(dirname "$out")/reproduce" "$out" 'theta090.0_*' 0 100 >> "$log" 2>&1 ;;
    reproduce_adaptive*)
      bash tools/link_beds.sh "$(dirname "$out")/reproduce" "$out" 'theta*' 0 100 >> "$log" 2>&1 ;;
    reproduce_flexible_vibration*)
      bash tools/link_beds.sh "$(dirname "$out")/reproduce" "$out" 'theta*' >> "$log" 2>&1 ;;
  esac
  echo "== $(date -u +%FT%TZ) $line" >> "$log"
  digests=()
  case "$job" in
    */pluviation|*/vibration@*) ;;
    *) [ -d "$JOB_QUEUE_DIGESTS" ] && digests=(--digests "$JOB_QUEUE_DIGESTS") ;;
  esac
  case "$job" in
    */vibration@*|*/pull_N*@rest)
      # Only as far as asked: stopped (checkpointed) once the state asked for is stored.
      upto=${job##*@}; job=${job%@*}
      if [ "$upto" = rest ]; then
        stored="$out/${job%/*}/$(printf 'pull_N%06d_u0.000.h5' "${job##*/pull_N}")"
      else
        stored="$out/${job%/*}/$(printf 'vibration_N%06d.h5' "$upto")"
      fi
      RAYON_NUM_THREADS=1 nice -n 19 "$bin" run "$pipe" --out "$out" "${digests[@]}" --only "$job" >> "$log" 2>&1 &
      jp=$!
      while kill -0 $jp 2>/dev/null && [ ! -e "$stored" ]; do sleep 2; done
      [ -e "$stored" ] && kill -TERM $jp 2>/dev/null
      wait $jp
      rc=$?
      # Stopped there is done as far as asked (a job not ready, exit 4, stays so).
      [ -e "$stored" ] && rc=0
      ;;
    *)
      RAYON_NUM_THREADS=1 nice -n 19 "$bin" run "$pipe" --out "$out" "${digests[@]}" --only "$job" >> "$log" 2>&1
      rc=$?
      ;;
  esac
  echo "== $(date -u +%FT%TZ) $line rc=$rc" >> "$log"
  if [ $rc -eq 3 ]; then
    locked "{ echo '$line'; cat '$queue'; } > '$queue.tmp' && mv '$queue.tmp' '$queue'; rm -f '$running/$$'"
    exit 3
  fi
  locked "rm -f '$running/$$'"
  if [ $rc -eq 4 ]; then
    # Not ready (its input is still being computed, or another lane holds it): second in line,
    # no try counted, at most JOB_QUEUE_MAX_WAITS (120) times.
    waits=$(locked "echo '$line' >> '$queue.waits'; grep -cxF '$line' '$queue.waits'")
    if [ "$waits" -le "${JOB_QUEUE_MAX_WAITS:-120}" ]; then
      locked "{ head -n 1 '$queue'; echo '$line'; tail -n +2 '$queue'; } > '$queue.tmp' && mv '$queue.tmp' '$queue'"
    else
      echo "== gave up waiting for $line after $waits tries" >> "$log"
    fi
    sleep ${JOB_QUEUE_RETRY_S:-60}
  elif [ $rc -ne 0 ]; then
    tries=$(locked "echo '$line' >> '$queue.tries'; grep -cxF '$line' '$queue.tries'")
    if [ "$tries" -lt 3 ]; then
      locked "echo '$line' >> '$queue'"
    else
      echo "== gave up on $line after $tries tries" >> "$log"
    fi
    sleep ${JOB_QUEUE_RETRY_S:-60}
  fi
done
