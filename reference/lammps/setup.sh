#!/usr/bin/env bash
# Reproducible setup of the LAMMPS python module used to produce golden files.
# Idempotent: safe to re-run.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="$ROOT/.venv-lammps"

if ! dpkg -s libmpich12 mpich >/dev/null 2>&1; then
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libmpich12 mpich
fi

if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c 'import lammps, numpy' >/dev/null 2>&1; then
  "$VENV/bin/pip" install --quiet lammps==2025.7.22.4.0 numpy
fi

# The wheel's liblammps wants libmpi.so.12; Debian's mpich ships libmpich.so.12.
MPICH="$(ldconfig -p | awk '/libmpich\.so\.12 /{print $NF; exit}')"
if [ -z "$MPICH" ]; then MPICH=/usr/lib/x86_64-linux-gnu/libmpich.so.12; fi
[ -e "$MPICH" ] || { echo "libmpich.so.12 not found" >&2; exit 1; }
mkdir -p "$VENV/mpilib"
ln -sfn "$MPICH" "$VENV/mpilib/libmpi.so.12"
echo "setup ok: $VENV (libmpi.so.12 -> $MPICH)"
