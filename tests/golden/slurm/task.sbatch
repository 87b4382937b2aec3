#!/bin/bash
# One array task of a tangle sweep: runs the manifest's line OFFSET + SLURM_ARRAY_TASK_ID.
# On SIGTERM (the time-limit warning asked for with --signal=B:TERM@margin, preemption, or
# `scancel -s TERM -b`) the signal goes to tangle, which saves a checkpoint and exits with 3;
# the task then requeues itself and resumes from that checkpoint. A cancelled job is not
# requeued. Exit codes: 0 done, 1 failed, 2 bad input.
set -uo pipefail
line=$((TANGLE_OFFSET + SLURM_ARRAY_TASK_ID + 1))
job=$(sed -n "${line}p" "$TANGLE_MANIFEST")
if [ -z "$job" ]; then
  echo "task.sbatch: no line $line in $TANGLE_MANIFEST" >&2
  exit 2
fi
echo "tangle task $job (SLURM job ${SLURM_JOB_ID}, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname)"
# The step loop uses as many threads as it is given CPUs (results do not depend on the count).
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
"$TANGLE" run "$TANGLE_PIPELINE" --out "$TANGLE_OUT" --only "$job" --jobs 1 &
child=$!
trap 'kill -TERM "$child" 2>/dev/null' TERM INT
wait "$child"
rc=$?
# A trapped signal ends `wait` early: wait again for tangle's own exit code.
while kill -0 "$child" 2>/dev/null; do
  wait "$child"
  rc=$?
done
if [ "$rc" -eq 3 ]; then
  state=$(squeue -h -j "$SLURM_JOB_ID" -o %T 2>/dev/null || true)
  if [ "$state" = RUNNING ]; then
    echo "tangle task $job: checkpoint saved; requeueing"
    scontrol requeue "$SLURM_JOB_ID"
    exit 0
  fi
  echo "tangle task $job: stopped ($state); not requeued"
fi
exit "$rc"
