#!/bin/bash
# The paired rigid-against-flexible study of issue 22 (docs/accuracy/rigid_vs_flexible.md):
#   tools/paired_study.sh SIZE [RUNS]     SIZE = 100 or 300 (pipelines/paired<SIZE>_*.toml)
# runs both pipelines into RUNS/paired<SIZE>_{flexible,rigid} (default ../runs) in two lanes,
# θ = 20° and 90°, one thread each, with a copy of target/release/tangle (RUNS/bin/tangle-paired,
# made once, so a rebuild does not change the binary under a running study). Rerun the same
# command to resume: finished jobs return at once, partial ones continue from their checkpoints.
# Jobs run in passes so that every pair gets its early states first: each vibration first only
# until N = 10 is stored and each pull only until its u/L = 0 snapshot (the relaxed bed that
# `tangle compare` measures; N = 10 before N = 0, whose pluviated bed is measured already,
# and the whole pulls from N = 10 first: they decide the vibration's model),
# each then stopped by SIGTERM (its checkpoint kept), then all to the end. Lane logs: RUNS/paired<SIZE>_lane{1,2}.log. Stop: pkill -TERM -f tangle-paired (each
# job saves its checkpoint; a lane then goes on to its next job, so stop the script first:
# pkill -f paired_study.sh). A kill at any instant loses only the steps since the last
# checkpoint. Compare with
#   target/release/tangle compare RUNS/paired<SIZE>_flexible RUNS/paired<SIZE>_rigid \
#       --reference-label flexible --other-label rigid --out docs/accuracy/paired<SIZE>
set -u
SIZE=${1:?usage: tools/paired_study.sh 100|300 [RUNS]}
cd "$(dirname "$0")/.."
R=$(realpath -m "${2:-../runs}")
mkdir -p "$R/bin"
T=$R/bin/tangle-paired
[ -x "$T" ] || { make build >/dev/null && cp target/release/tangle "$T"; }
export RAYON_NUM_THREADS=1
run() { nice -n 5 "$T" run "pipelines/paired${SIZE}_$1.toml" --out "$R/paired${SIZE}_$1" --only "$2"; }
job() { # model job: to the end
  echo "$(date -u +%FT%TZ) start $1 $2"; run "$1" "$2"; echo "$(date -u +%FT%TZ) end $1 $2 rc=$?"
}
until_file() { # model job file: until the file exists (or the job ends), then stopped
  [ -e "$R/paired${SIZE}_$1/$3" ] && return
  echo "$(date -u +%FT%TZ) start $1 $2 until $3"
  # Started directly (not through `run`, a function: in the background that is a subshell,
  # and SIGTERM to it would leave tangle running).
  nice -n 5 "$T" run "pipelines/paired${SIZE}_$1.toml" --out "$R/paired${SIZE}_$1" --only "$2" &
  local pid=$!
  while kill -0 $pid 2>/dev/null && [ ! -e "$R/paired${SIZE}_$1/$3" ]; do sleep 5; done
  sleep 1; kill -TERM $pid 2>/dev/null; wait $pid
  echo "$(date -u +%FT%TZ) stopped $1 $2 rc=$?"
}
each() { for s in 1 2 3; do for m in flexible rigid; do eval "$1"; done; done; }
lane() { # theta
  local t=$1 s m n
  each 'job $m theta${t}_seed$s/pluviation'
  each 'until_file $m theta${t}_seed$s/vibration theta${t}_seed$s/vibration_N000010.h5'
  for n in 10 0; do each 'until_file $m theta${t}_seed$s/pull_N$n theta${t}_seed$s/pull_N$(printf %06d $n)_u0.000.h5'; done
  for n in 10 0; do each 'job $m theta${t}_seed$s/pull_N$n'; done
  each 'job $m theta${t}_seed$s/vibration'
  each 'until_file $m theta${t}_seed$s/pull_N100 theta${t}_seed$s/pull_N000100_u0.000.h5'
  each 'job $m theta${t}_seed$s/pull_N100'
}
lane 020.0 >> "$R/paired${SIZE}_lane1.log" 2>&1 &
lane 090.0 >> "$R/paired${SIZE}_lane2.log" 2>&1 &
wait
