#!/bin/bash
# Usage: tools/link_beds.sh SRC DST CHAINS N...
# Links the pluviation and the vibration states at the given N of the chain folders of the run
# folder SRC matching the glob CHAINS (e.g. 'theta090.0_*') into the same chain folders of DST (hard links, or copies across file systems),
# leaving any file DST already has. A pipeline whose pluviation and vibration tables equal
# SRC's (the quasi-static check of pipelines/reproduce_speed_*.toml) then finds those stages
# done and only pulls. States are read-only once written, so sharing them is safe.
set -euo pipefail
src=$1; dst=$2; glob=$3; shift 3
[ -d "$src" ] || { echo "link_beds: $src: no such run folder (run pipelines/reproduce.toml first)" >&2; exit 2; }
for chain in "$src"/$glob; do
  [ -d "$chain" ] || continue
  name=$(basename "$chain")
  files=("$chain/pluviation.h5")
  for n in "$@"; do files+=("$chain/$(printf 'vibration_N%06d.h5' "$n")"); done
  for f in "${files[@]}"; do
    [ -f "$f" ] || continue
    mkdir -p "$dst/$name"
    t="$dst/$name/$(basename "$f")"
    [ -e "$t" ] || ln "$f" "$t" 2>/dev/null || cp "$f" "$t"
  done
done
