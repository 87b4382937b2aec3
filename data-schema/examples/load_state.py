"""Loads a tangle pull file with h5py: the particle state and the force-extension curve.

Usage: python data-schema/examples/load_state.py runs/quick/theta090.0_seed1/pull_N000002.h5
"""
import json
import sys

import h5py
import numpy as np

with h5py.File(sys.argv[1], "r") as f:
    print(f"stage {f.attrs['stage']}, theta {f.attrs['theta_deg']} deg, seed {f.attrs['seed']}, "
          f"N = {f.attrs['cycles']} cycles, t = {f.attrs['time']:.4f} s")
    x = f["particles/position"][...]            # (n, 3) m
    staple = f["particles/staple"][...]         # (n,) staple index of each sphere
    first = f["staples/first_sphere"][...]      # staple k owns spheres first[k]:first[k+1]
    print(f"{x.shape[0]} spheres in {len(first) - 1} staples; bed spans "
          f"z = {x[:, 2].min() * 1e3:.2f} .. {x[:, 2].max() * 1e3:.2f} mm")
    config = json.loads(f.attrs["config"])
    print(f"configuration: {config['pluviation']['staples']} staples, "
          f"vibration {config['vibration']['frequency']} Hz")
    if "pull" in f:
        u_over_l = f["pull/extension_ratio"][...]
        force = f["pull/force"][...]            # N, mean of the two rod sets
        k = int(np.argmax(force))
        print(f"force curve: {len(force)} samples to u/L = {u_over_l[-1]:.3f}; "
              f"peak {force[k]:.3e} N at u/L = {u_over_l[k]:.3f}")
