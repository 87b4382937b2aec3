#!/usr/bin/env bash
# Regenerate tests/golden/lammps_*.json from LAMMPS (pip wheel).
# Usage: reference/lammps/run_golden.sh [bond] [contact]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="$ROOT/.venv-lammps"
[ -x "$VENV/bin/python" ] || bash "$ROOT/reference/lammps/setup.sh"
export LD_LIBRARY_PATH="$VENV/mpilib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export OMP_NUM_THREADS=1
exec "$VENV/bin/python" "$ROOT/reference/lammps/golden.py" "$@"
