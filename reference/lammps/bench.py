#!/usr/bin/env python3
"""LAMMPS half of tangle's side-by-side speed benchmark.

    mpiexec.mpich -np 2 .venv-lammps/bin/python reference/lammps/bench.py DIR --steps K [--warmup W]

(or reference/lammps/run_bench.sh DIR --steps K ...). DIR holds data.lmp and
params.json written by `tangle bench lammps-scene` (or make_test_scene.py).
Runs W untimed steps, then K timed steps; prints the LAMMPS timer breakdown of
the timed run and, as the last line, `sphere-steps/s: <number>` (spheres * K /
wall seconds of the timed `run K`, time.perf_counter on rank 0). Only rank 0
prints. `--print-input` echoes the LAMMPS commands.
"""
import argparse
import atexit
import json
import os
import re
import shutil
import sys
import tempfile
import time

from lammps import lammps


def f(x):
    return repr(float(x))


def data_extents(path):
    """Largest diameter and largest bond length in a data file (for the comm cutoff)."""
    pos, dmax, bonds, sec = {}, 0.0, [], None
    with open(path) as fh:
        for line in fh:
            t = line.split("#")[0].split()
            if not t:
                continue
            if t[0] in ("Atoms", "Velocities", "Bonds", "Masses"):
                sec = t[0]
                continue
            if sec == "Atoms" and len(t) >= 8:
                pos[int(t[0])] = tuple(float(v) for v in t[5:8])
                dmax = max(dmax, float(t[3]))
            elif sec == "Bonds" and len(t) >= 4:
                bonds.append((int(t[2]), int(t[3])))
    bmax = 0.0
    for i, j in bonds:
        a, b = pos[i], pos[j]
        bmax = max(bmax, sum((p - q) ** 2 for p, q in zip(a, b)) ** 0.5)
    return dmax, bmax


def build_commands(dirpath, p):
    c, b, w = p["contact"], p["bond"], p["walls"]
    dmax, bmax = data_extents(os.path.join(dirpath, "data.lmp"))
    skin = float(p["skin"])
    # Ghost cutoff: the pair needs dmax + skin (LAMMPS's default); bonded partners on another
    # rank must be ghosts too. 1.5 x longest bond + skin is LAMMPS's own estimate (below it
    # LAMMPS warns "Communication cutoff ... is shorter than a bond length based estimate").
    comm_cut = max(dmax, 1.5 * bmax) + skin
    law = (f"hertz/material {f(c['youngs_modulus'])} {f(c['restitution'])} {f(c['poisson_ratio'])} "
           f"tangential mindlin NULL {f(c['tangential_damping_ratio'])} {f(c['friction'])} "
           f"damping tsuji")
    vib = p.get("vibration")
    wig = ""
    if vib:
        wig = f" wiggle z {f(vib['amplitude'])} {f(1.0 / float(vib['frequency']))}"
    data = os.path.join(dirpath, "data.lmp").replace("\\", "/")
    cmds = f"""
units si
atom_style bpm/sphere
dimension 3
boundary f f m
newton on off
comm_modify vel yes cutoff {f(comm_cut)}
special_bonds lj 0 1 1 coul 1 1 1
read_data {data}
bond_style bpm/rotational break no smooth no
bond_coeff 1 {f(b['k_r'])} {f(b['k_s'])} {f(b['k_t'])} {f(b['k_b'])} 0 0 0 0 {f(b['gamma_n'])} {f(b['gamma_s'])} {f(b['gamma_r'])} {f(b['gamma_t'])}
pair_style granular
pair_coeff * * {law}
neighbor {f(skin)} bin
neigh_modify delay 0 every 1 check yes exclude molecule/intra all
fix integ all nve/bpm/sphere
fix grav all gravity {f(p['gravity'])} vector 0 0 -1
fix floor all wall/gran granular {law} zplane {f(w['bottom_z'])} NULL{wig}
fix wallx all wall/gran granular {law} xplane {f(w['x'][0])} {f(w['x'][1])}{wig}
fix wally all wall/gran granular {law} yplane {f(w['y'][0])} {f(w['y'][1])}{wig}
timestep {f(p['dt'])}
thermo_style custom step atoms ke
thermo 0
"""
    return [ln.strip() for ln in cmds.strip().splitlines() if ln.strip()]


def parse_timing(log_text):
    """Breakdown table and counters of the last run in a LAMMPS log."""
    runs = log_text.split("Loop time of ")
    if len(runs) < 2:
        return None
    last = runs[-1]
    out = {"loop": float(last.split()[0]), "sections": {}}
    table = last.split("MPI task timing breakdown:", 1)
    if len(table) == 2:
        for line in table[1].splitlines()[2:]:
            cols = [x.strip() for x in line.split("|")]
            if len(cols) != 6:
                if out["sections"]:
                    break
                continue
            out["sections"][cols[0]] = float(cols[2])       # avg time over ranks, s
    for key, pat in (("neighbor_builds", r"Neighbor list builds = (\d+)"),
                     ("dangerous_builds", r"Dangerous builds = (\d+)"),
                     ("neighbors_total", r"Total # of neighbors = (\d+)")):
        m = re.search(pat, last)
        if m:
            out[key] = int(m.group(1))
    m = re.search(r"Performance:.*", last)
    out["performance"] = m.group(0) if m else None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--warmup", type=int, default=0)
    ap.add_argument("--print-input", action="store_true")
    a = ap.parse_args()

    with open(os.path.join(a.dir, "params.json")) as fh:
        p = json.load(fh)

    lmp = lammps(cmdargs=["-nocite", "-screen", "none", "-log", "none"])
    rank = lmp.extract_setting("world_rank")
    nprocs = lmp.extract_setting("world_size")
    # Only rank 0 writes the log (the timing breakdown is parsed from it).
    logdir = tempfile.mkdtemp(prefix="tangle-lammps-bench-") if rank == 0 else None
    if logdir:
        atexit.register(shutil.rmtree, logdir, True)
    logfile = os.path.join(logdir, "log.lammps") if rank == 0 else "none"
    lmp.command(f"log {logfile}")

    def say(*args):
        if rank == 0:
            print(*args, flush=True)

    cmds = build_commands(a.dir, p)
    for line in cmds:
        if a.print_input:
            say(line)
        lmp.command(line)

    natoms = lmp.get_natoms()
    nspheres = int(p.get("spheres", natoms))
    if nspheres != natoms:
        say(f"warning: params.json says {nspheres} spheres, LAMMPS read {natoms}")
        nspheres = natoms

    # Setup (neighbour lists, first forces) is not timed, as on tangle's side.
    lmp.command(f"run {a.warmup}")
    t0 = time.perf_counter()
    lmp.command(f"run {a.steps} pre no post yes")
    seconds = time.perf_counter() - t0
    lost = natoms - lmp.get_natoms()
    ke = lmp.get_thermo("ke")
    lmp.close()                      # flushes the log

    omp = os.environ.get("OMP_NUM_THREADS", "?")
    say(f"LAMMPS {p.get('scene', '?')}: {natoms} spheres, {p.get('bonds', '?')} bonds, "
        f"{p.get('staples', '?')} staples; {nprocs} MPI rank(s), OMP_NUM_THREADS={omp}")
    say(f"dt = {p['dt']:.6g} s, skin = {p['skin']:.6g} m, vibration = {p.get('vibration')}")
    say(f"warmup {a.warmup} steps, timed {a.steps} steps in {seconds:.4f} s "
        f"({a.steps / seconds:.1f} steps/s)")
    if rank == 0:
        with open(logfile) as fh:
            log_text = fh.read()
        warnings = sorted({ln.strip() for ln in log_text.splitlines() if ln.startswith("WARNING")})
        for wmsg in warnings:
            say(wmsg)
        t = parse_timing(log_text)
        if t and t["sections"]:
            tot = sum(t["sections"].values()) or 1.0
            say(f"LAMMPS loop time {t['loop']:.4f} s; breakdown (avg over ranks, fraction of loop):")
            for name in ("Pair", "Bond", "Neigh", "Comm", "Modify", "Output", "Other"):
                if name in t["sections"]:
                    say(f"  {name:7s} {t['sections'][name] / tot:7.4f}  ({t['sections'][name]:.4f} s)")
            for key in ("neighbor_builds", "dangerous_builds", "neighbors_total"):
                if key in t:
                    say(f"  {key.replace('_', ' ')}: {t[key]}")
        else:
            say("(no timing breakdown found in the LAMMPS log)")
        say(f"  kinetic energy at the end: {ke:.6g} J")
        if lost:
            say(f"warning: {lost} atoms lost")
    say(f"sphere-steps/s: {nspheres * a.steps / seconds:.6g}")


if __name__ == "__main__":
    main()
