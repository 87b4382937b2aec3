#!/bin/bash
# The reproduction's jobs (issue 23) in the order that settles the most first, as a queue for
# tools/job_queue.sh (one `PIPELINE OUT JOB` a line):
#
#   tools/reproduce_queue.sh [RUNS] > RUNS/queue.txt        (RUNS default ../runs)
#
# First the θ = 90° beds and the quasi-static check (the default speed against half and double
# at N = 0 and 100, seed by seed: if the default is not quasi-static every main pull must be
# redone, so it is learnt first) with the adaptive staples' check beside it (the same beds
# pulled adaptive, pipelines/reproduce_adaptive.toml: if it holds, the rest may pull cheaper),
# the unconfined vibrations, then the θ = 20° vibrations and
# N = 0 pulls, then the main grid's other pulls from the largest N down. Jobs done already
# return at once when their turn comes; the finite-size runs are left to `make reproduce`.
set -u
R=$(realpath -m "${1:-../runs}")
M="pipelines/reproduce.toml $R/reproduce"
H="pipelines/reproduce_speed_half.toml $R/reproduce_speed_half"
D="pipelines/reproduce_speed_double.toml $R/reproduce_speed_double"
A="pipelines/reproduce_adaptive.toml $R/reproduce_adaptive"
for s in 1 2 3; do echo "$M theta090.0_seed$s/pluviation"; done
for s in 1 2 3; do echo "$M theta090.0_seed$s/vibration"; done
for s in 1 2 3; do
  for n in 0 100; do
    echo "$M theta090.0_seed$s/pull_N$n"
    echo "$D theta090.0_seed$s/pull_N$n"
    echo "$A theta090.0_seed$s/pull_N$n"
    echo "$H theta090.0_seed$s/pull_N$n"
  done
done
for s in 1 2 3; do echo "$M theta090.0_seed$s/unconfined"; done
for s in 1 2 3; do echo "$M theta020.0_seed$s/pluviation"; done
for s in 1 2 3; do echo "$M theta020.0_seed$s/vibration"; done
for s in 1 2 3; do echo "$M theta020.0_seed$s/pull_N0"; echo "$A theta020.0_seed$s/pull_N0"; done
for n in 5000 1000 300 10; do
  for s in 1 2 3; do
    for t in 020.0 090.0; do echo "$M theta${t}_seed$s/pull_N$n"; done
  done
done
for s in 1 2 3; do echo "$M theta020.0_seed$s/pull_N100"; echo "$A theta020.0_seed$s/pull_N100"; done
