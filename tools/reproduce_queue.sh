#!/bin/bash
# The reproduction's jobs (issue 23) in the order that settles the most first, as a queue for
# tools/job_queue.sh (one `PIPELINE OUT JOB` a line):
#
#   tools/reproduce_queue.sh [RUNS] > RUNS/queue.txt        (RUNS default ../runs)
#
# First the beds, seed by seed their vibrations to N = 100 and pulls at N = 0 of both angles
# (claim 1, and the seed noise every check is judged by), each pull beside its checks: the
# same bed pulled at double speed (the quasi-static check, θ = 90°) and with adaptive staples
# (pipelines/reproduce_adaptive.toml: if that holds, the rest may pull cheaper); the beds at
# rest after N = 10, 300 and 1,000 (a pull's first minutes, to its u/L = 0 snapshot: ⟨T⟩
# against N, claims 4 and 5, before the pulls); then the pulls at N = 100 with their checks;
# the same beds vibrated with flexible staples (issue 22's check of the rigid vibration: their
# beds at rest after N = 10 first, then to N = 100 and pulled to u/L = 0.4, their pulls at
# N = 10 after the main run's); the vibrations to their end and the beds at rest after them;
# the unconfined vibrations; the half-speed pulls
# (the costliest check: 2x a default pull's time); then the main grid's other pulls from the
# largest N down. Jobs done already, or measured in the committed digests and needed by no
# job still to run, return at once when their turn comes, and a job whose input is not
# stored yet comes round again (exit 4); the finite-size runs (50 and 300 staples before the
# main grid's other pulls, 1,000 after them) close it.
set -u
R=$(realpath -m "${1:-../runs}")
M="pipelines/reproduce.toml $R/reproduce"
H="pipelines/reproduce_speed_half.toml $R/reproduce_speed_half"
D="pipelines/reproduce_speed_double.toml $R/reproduce_speed_double"
A="pipelines/reproduce_adaptive.toml $R/reproduce_adaptive"
V="pipelines/reproduce_flexible_vibration.toml $R/reproduce_flexible_vibration"
for s in 1 2 3; do
  for t in 090.0 020.0; do echo "$M theta${t}_seed$s/pluviation"; done
done
for s in 1 2 3; do
  # The N = 0 and 100 pulls need the vibration only that far (half a minute a chain): the
  # rest of it comes before the pulls from larger N.
  for t in 090.0 020.0; do echo "$M theta${t}_seed$s/vibration@100"; done
  for t in 090.0 020.0; do echo "$M theta${t}_seed$s/pull_N0"; done
  echo "$A theta090.0_seed$s/pull_N0"
  echo "$D theta090.0_seed$s/pull_N0"
  echo "$A theta020.0_seed$s/pull_N0"
done
# ⟨T⟩ at rest against N (claims 4 and 5): each chain vibrated to N = 1,000 (6 min) and its
# beds at rest (a pull's first minutes each; N = 100's come with the pulls below).
for s in 1 2 3; do
  for t in 090.0 020.0; do
    echo "$M theta${t}_seed$s/vibration@1000"
    for n in 10 300 1000; do echo "$M theta${t}_seed$s/pull_N$n@rest"; done
  done
done
for s in 1 2 3; do
  echo "$M theta090.0_seed$s/pull_N100"
  echo "$A theta090.0_seed$s/pull_N100"
  echo "$D theta090.0_seed$s/pull_N100"
  echo "$M theta020.0_seed$s/pull_N100"
  echo "$A theta020.0_seed$s/pull_N100"
done
# Issue 22's check at rest, its cheap half first: each bed vibrated 10 cycles with flexible
# staples (~6 min a chain) and its rest, paired with the main run's (the report's checks).
for s in 1 2 3; do
  for t in 020.0 090.0; do
    echo "$V theta${t}_seed$s/vibration@10"
    echo "$V theta${t}_seed$s/pull_N10@rest"
  done
done
for s in 1 2 3; do
  for t in 020.0 090.0; do
    echo "$V theta${t}_seed$s/vibration"
    echo "$V theta${t}_seed$s/pull_N100"
  done
done
for s in 1 2 3; do
  for t in 090.0 020.0; do echo "$M theta${t}_seed$s/vibration"; done
done
for s in 1 2 3; do
  for t in 020.0 090.0; do echo "$M theta${t}_seed$s/pull_N5000@rest"; done
done
for s in 1 2 3; do echo "$M theta090.0_seed$s/unconfined"; done
for s in 1 2 3; do
  for n in 0 100; do echo "$H theta090.0_seed$s/pull_N$n"; done
done
# The finite-size check (pipelines/reproduce_size*.toml): the beds as pluviated, the pulls
# at N = 0 and the beds at rest after N = 100; 50 and 300 staples here (a 300-staple pull to
# u/L = 0.4 costs about a main pull), 1,000 (flexible pluviation ~1 h a bed, its pull only the
# rods' insertion) after the main grid.
size() {
  local z="pipelines/reproduce_size$1.toml $R/reproduce_size$1"
  for s in 1 2 3; do
    for t in 090.0 020.0; do
      for j in pluviation pull_N0 vibration@100 pull_N100@rest; do echo "$z theta${t}_seed$s/$j"; done
    done
  done
}
size 50
size 300
for n in 5000 1000 300 10; do
  for s in 1 2 3; do
    for t in 020.0 090.0; do echo "$M theta${t}_seed$s/pull_N$n"; done
  done
done
# The flexible vibration's pulls at N = 10 pair with the main run's, which come just above.
for s in 1 2 3; do
  for t in 020.0 090.0; do echo "$V theta${t}_seed$s/pull_N10"; done
done
size 1000
