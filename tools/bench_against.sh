#!/bin/bash
# make bench's LAMMPS table for two tangle binaries at once, interleaved per scene (new,
# baseline, LAMMPS on 2 ranks), so their ratios come from the same minutes of a noisy host:
#   NEW=target/release/tangle BASE=/path/to/older/tangle tools/bench_against.sh
# (run `bash reference/lammps/setup.sh` once first).
cd "$(dirname "$0")/.."
NEW=${NEW:-target/release/tangle}; BASE=${BASE:?set BASE to the baseline binary}
printf '%-11s %7s %7s %12s %12s %12s %7s %7s\n' scene staples steps new base LAMMPS new/L base/L
for scene in pluviation vibration; do
  for n in 100 300 1000; do
    steps=$( [ $n -le 100 ] && echo 3000 || { [ $n -le 300 ] && echo 1500 || echo 500; } )
    t=$($NEW bench speed --scene $scene --staples $n --steps $steps | grep '^sphere-steps/s' | awk '{print $2}')
    b=$($BASE bench speed --scene $scene --staples $n --steps $steps | grep '^sphere-steps/s' | awk '{print $2}')
    $NEW bench lammps-scene --scene $scene --staples $n --out target/bench-lammps/$scene-$n >/dev/null
    l=$(reference/lammps/run_bench.sh target/bench-lammps/$scene-$n --steps $steps --warmup 200 | tail -1 | awk '{print $2}')
    printf '%-11s %7s %7s %12.4e %12.4e %12.4e %7.2f %7.2f\n' $scene $n $steps $t $b $l $(awk "BEGIN { print $t / $l }") $(awk "BEGIN { print $b / $l }")
  done
done
