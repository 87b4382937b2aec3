#!/usr/bin/env python3
"""How far two pulls' force curves part: sample by sample over the samples both hold.

    .venv/bin/python tools/pull_curve_diff.py REFERENCE.h5 OTHER.h5 [OTHER2.h5 ...]

Each file is a pull's state (`pull_N<N>.h5`) or its checkpoint (`pull_N<N>_checkpoint.h5`, a pull
in progress); both must sample the same u/L grid (the same pipeline's pull). Prints, per other
file, the mean and rms of its force minus the reference's (mN, the first sample, the bed at rest,
left out), in how many samples it is lower, and both curves' mean and largest force. Used for the
multi-rate check in docs/accuracy.md ("Multi-rate steps"), e.g.

    .venv/bin/python tools/pull_curve_diff.py \\
        ../runs/paired100_flexible/theta090.0_seed1/pull_N000000.h5 \\
        ../runs/paired100_twin/theta090.0_seed1/pull_N000000.h5 \\
        ../runs/paired100_multirate/theta090.0_seed1/pull_N000000.h5
"""
import sys

import h5py
import numpy as np


def curve(path):
    """(u/L, force in mN) of a pull file."""
    with h5py.File(path, "r") as f:
        if "pull" not in f:
            sys.exit(f"{path}: no `pull` group (not a pull state or checkpoint)")
        p = f["pull"]
        return p["extension_ratio"][()], p["force"][()] * 1e3


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    u_ref, f_ref = curve(argv[1])
    for path in argv[2:]:
        u, f = curve(path)
        n = min(len(f), len(f_ref))
        if n < 2:
            sys.exit(f"{path}: fewer than two samples in common")
        if not np.allclose(u[1:n], u_ref[1:n], rtol=0.0, atol=1e-3):
            sys.exit(f"{path}: its samples are not at the reference's u/L")
        d = f[1:n] - f_ref[1:n]
        print(
            f"{path}: {n - 1} samples to u/L = {u_ref[n - 1]:.3f}; "
            f"minus reference: mean {d.mean():+.2f} mN, rms {np.sqrt((d * d).mean()):.2f} mN, "
            f"lower in {(d < 0).sum()} of {n - 1}; "
            f"mean force {f[1:n].mean():.2f} against {f_ref[1:n].mean():.2f} mN, "
            f"largest {f[1:n].max():.2f} against {f_ref[1:n].max():.2f} mN"
        )


if __name__ == "__main__":
    main(sys.argv)
