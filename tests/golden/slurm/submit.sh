#!/bin/bash
# Submits pipeline `tiny-long` to SLURM: 2 chains x 4 stages as job arrays (2 per stage).
# Written by `tangle slurm`; rerunning it after a partial run only redoes missing stages
# (completed tasks find their outputs valid and exit at once). Stop the whole sweep with
#   scancel -n tangle-tiny-long
set -euo pipefail
shopt -s inherit_errexit
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export TANGLE="${TANGLE:-/opt/tangle/bin/tangle}"
export TANGLE_PIPELINE="$HERE/pipeline.toml"
export TANGLE_OUT=/scratch/runs/tiny-long
mkdir -p "$HERE/logs"
: > "$HERE/jobids.txt"
submit() { # stage time chunk first count dependency
  local id; id=$(sbatch --job-name=tangle-tiny-long --cpus-per-task=2 --mem=514M --signal=B:TERM@300 --requeue --open-mode=append --parsable --partition=compute --account=granular --qos=long --time="$2" --array=0-$(($5 - 1))%4 \
    --output="$HERE/logs/$1-%A_%a.out" --export=ALL,TANGLE_MANIFEST="$HERE/manifests/$1.txt",TANGLE_OFFSET=$4 \
    ${6:+--dependency=$6 --kill-on-invalid-dep=yes} \
    "$HERE/task.sbatch") || { echo "submit.sh: sbatch failed for $1 chunk $3" >&2; exit 1; }
  id=${id%%;*}
  echo "$1 $3 $id" >> "$HERE/jobids.txt"
  echo "$1 chunk $3: job array $id" >&2
  echo "$id"
}
# chains 0..0
PLUVIATION_0=$(submit pluviation 0-00:12:00 0 0 1 "")
VIBRATION_0=$(submit vibration 2-00:00:00 0 0 1 "aftercorr:$PLUVIATION_0")
PULL_N0_0=$(submit pull_N0 0-00:11:00 0 0 1 "aftercorr:$VIBRATION_0")
PULL_N6_0=$(submit pull_N6 0-00:11:00 0 0 1 "aftercorr:$VIBRATION_0")
# chains 1..1
PLUVIATION_1=$(submit pluviation 0-00:12:00 1 1 1 "")
VIBRATION_1=$(submit vibration 2-00:00:00 1 1 1 "aftercorr:$PLUVIATION_1")
PULL_N0_1=$(submit pull_N0 0-00:11:00 1 1 1 "aftercorr:$VIBRATION_1")
PULL_N6_1=$(submit pull_N6 0-00:11:00 1 1 1 "aftercorr:$VIBRATION_1")
# Analysis of whatever completed, once every task has ended (afterany).
ANALYSIS=$(sbatch --job-name=tangle-tiny-long --cpus-per-task=2 --mem=514M --signal=B:TERM@300 --requeue --open-mode=append --parsable --partition=compute --account=granular --qos=long --time=1:00:00 --output="$HERE/logs/analysis-%j.out" \
  --dependency=afterany:$VIBRATION_0:$PULL_N0_0:$PULL_N6_0:$VIBRATION_1:$PULL_N0_1:$PULL_N6_1 --wrap="\"$TANGLE\" analyze \"$TANGLE_OUT\"")
ANALYSIS=${ANALYSIS%%;*}
echo "analysis 0 $ANALYSIS" >> "$HERE/jobids.txt"
echo "submitted 8 stage arrays and the analysis ($ANALYSIS) as job name tangle-tiny-long; ids in $HERE/jobids.txt" >&2
