#!/usr/bin/env python3
"""Write a small benchmark scene in the format of `tangle bench lammps-scene`
(DIR/data.lmp + DIR/params.json), for testing bench.py without the Rust side.

Straight chains of `--per-chain` spheres (d = s = 0.45 mm, steel density) lying
horizontally in the paper's 60 x 40 mm box, `--per-layer` (4) to a layer 3 d
apart, layers alternating x / y orientation and stacked so that crossing chains
touch (the bottom layer touches the floor), with small random velocities.
Material and bond stiffnesses follow the paper model used in golden.py.

    python make_test_scene.py DIR [--chains 10] [--per-chain 54] [--per-layer 4] [--scene pluviation|vibration]
"""
import argparse
import json
import math
import os
import random

d = 0.45e-3
r = d / 2
s = 0.45e-3
rho = 7850.0
L_spine, L_leg = 12.27e-3, 5.78e-3
g = 9.81
A = math.pi * d**2 / 4
m_staple = rho * A * (L_spine + 2 * L_leg)
E = 1e8 * m_staple * g / L_spine**2
nu = 0.3
G = E / (2 * (1 + nu))
I = math.pi * d**4 / 64
J = 2 * I
BOX_X, BOX_Y = 60e-3, 40e-3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--chains", type=int, default=10)
    ap.add_argument("--per-chain", type=int, default=54)
    ap.add_argument("--scene", choices=["pluviation", "vibration"], default="pluviation")
    ap.add_argument("--per-layer", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rnd = random.Random(a.seed)
    n = a.per_chain
    length = (n - 1) * s
    pitch = 3 * d                      # spacing between chains in a layer
    lift = 0.995 * d                   # layer spacing: crossing chains of layers touch (small overlap)

    atoms, bonds = [], []
    layer, slot = 0, 0
    for c in range(a.chains):
        along_x = layer % 2 == 0
        span = (BOX_Y if along_x else BOX_X) - 4 * d
        per_layer = max(1, min(a.per_layer, int(span / pitch)))
        if slot >= per_layer:
            layer, slot = layer + 1, 0
            along_x = layer % 2 == 0
            span = (BOX_Y if along_x else BOX_X) - 4 * d
            per_layer = max(1, min(a.per_layer, int(span / pitch)))
        off = (slot - 0.5 * (per_layer - 1)) * pitch
        z0 = 0.995 * r + layer * lift      # bottom layer touches the floor
        v = [rnd.uniform(-0.01, 0.01), rnd.uniform(-0.01, 0.01), rnd.uniform(-0.05, 0.0)]
        first = len(atoms) + 1
        for k in range(n):
            t = -0.5 * length + k * s
            x, y = (t, off) if along_x else (off, t)
            atoms.append((c + 1, x, y, z0, v))
        for k in range(n - 1):
            bonds.append((first + k, first + k + 1))
        slot += 1

    zmax = max(at[3] for at in atoms)
    margin = 5e-3
    vol = 4 / 3 * math.pi * r**3
    ms = m_staple / 54
    density = ms / vol
    lines = [f"make_test_scene {a.scene}: {len(atoms)} spheres, {len(bonds)} bonds", "",
             f"{len(atoms)} atoms", "1 atom types", f"{len(bonds)} bonds", "1 bond types", "",
             f"{-0.5 * BOX_X - margin:e} {0.5 * BOX_X + margin:e} xlo xhi",
             f"{-0.5 * BOX_Y - margin:e} {0.5 * BOX_Y + margin:e} ylo yhi",
             f"{-margin - 3e-3:e} {zmax + 20e-3:e} zlo zhi", "", "Atoms # bpm/sphere", ""]
    for i, (mol, x, y, z, _) in enumerate(atoms):
        lines.append(f"{i + 1} {mol} 1 {d:e} {density:e} {x:e} {y:e} {z:e}")
    lines += ["", "Velocities", ""]
    for i, (_, _, _, _, v) in enumerate(atoms):
        lines.append(f"{i + 1} {v[0]:e} {v[1]:e} {v[2]:e} 0 0 0")
    lines += ["", "Bonds", ""]
    for k, (i, j) in enumerate(bonds):
        lines.append(f"{k + 1} 1 {i} {j}")
    os.makedirs(a.dir, exist_ok=True)
    with open(os.path.join(a.dir, "data.lmp"), "w") as fh:
        fh.write("\n".join(lines) + "\n")

    k_r, k_s, k_b, k_t = E * A / s, G * A / s, E * I / s, G * J / s
    zeta = 0.1
    inertia = 0.4 * ms * r**2
    params = dict(
        scene=a.scene, spheres=len(atoms), bonds=len(bonds), staples=a.chains,
        dt=2e-5 * math.sqrt(L_spine / g), skin=0.25 * d, gravity=g,
        contact=dict(youngs_modulus=E, poisson_ratio=nu, restitution=0.5, friction=0.3,
                     tangential_damping_ratio=1.0),
        bond=dict(k_r=k_r, k_s=k_s, k_t=k_t, k_b=k_b,
                  gamma_n=2 * zeta * math.sqrt(k_r * ms / 2),
                  gamma_s=2 * zeta * math.sqrt(k_s * ms / 2),
                  gamma_r=2 * zeta * math.sqrt(k_b * inertia / 2) / (s / 2),
                  gamma_t=2 * zeta * math.sqrt(k_t * inertia / 2) / 0.5),
        walls=dict(bottom_z=0.0, x=[-0.5 * BOX_X, 0.5 * BOX_X], y=[-0.5 * BOX_Y, 0.5 * BOX_Y]),
        vibration=dict(amplitude=2.5e-3, frequency=20.0) if a.scene == "vibration" else None,
    )
    with open(os.path.join(a.dir, "params.json"), "w") as fh:
        json.dump(params, fh, indent=2)
    print(f"wrote {a.dir}: {len(atoms)} spheres, {len(bonds)} bonds")


if __name__ == "__main__":
    main()
