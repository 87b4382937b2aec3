#!/usr/bin/env bash
# LAMMPS half of the side-by-side speed benchmark (see README.md, "Speed benchmark").
# Usage: reference/lammps/run_bench.sh DIR --steps K [--warmup W] [--print-input]
# MPI ranks: TANGLE_LAMMPS_RANKS (default 2). Last line: `sphere-steps/s: <number>`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="$ROOT/.venv-lammps"
RANKS="${TANGLE_LAMMPS_RANKS:-2}"
die() { echo "run_bench.sh: $*" >&2; exit 1; }
[ $# -ge 1 ] || die "usage: run_bench.sh DIR --steps K [--warmup W]"
[ -f "$1/data.lmp" ] && [ -f "$1/params.json" ] || die "$1 must hold data.lmp and params.json (tangle bench lammps-scene)"
if [ ! -x "$VENV/bin/python" ] || ! command -v mpiexec.mpich >/dev/null 2>&1; then
  bash "$ROOT/reference/lammps/setup.sh" || die "LAMMPS setup failed (reference/lammps/setup.sh)"
fi
command -v mpiexec.mpich >/dev/null 2>&1 || die "mpiexec.mpich not found (Debian package mpich)"
export LD_LIBRARY_PATH="$VENV/mpilib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export OMP_NUM_THREADS=1
rc=0
mpiexec.mpich -np "$RANKS" "$VENV/bin/python" "$ROOT/reference/lammps/bench.py" "$@" || rc=$?
[ "$rc" -eq 0 ] || die "LAMMPS benchmark failed (exit $rc, $RANKS MPI ranks)"
