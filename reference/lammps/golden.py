#!/usr/bin/env python3
"""Generate LAMMPS reference ("golden") data for tangle's Rust tests.

Run through reference/lammps/run_golden.sh (sets up LD_LIBRARY_PATH for the
pip LAMMPS wheel).  Writes tests/golden/lammps_bond.json and
tests/golden/lammps_contact.json.  Everything is in SI units.

Only the `lammps` python module is used: each case builds its own LAMMPS
instance (serial), and every LAMMPS command issued is recorded verbatim in the
JSON ("lammps_input"), so a case can be replayed with the plain `lmp`
executable as well.
"""
import json
import math
import os
import sys

import numpy as np
from lammps import lammps

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
OUTDIR = os.path.join(ROOT, "tests", "golden")

# ----------------------------------------------------------------------------
# Material (SI)
# ----------------------------------------------------------------------------
d = 0.45e-3                    # sphere diameter
r = d / 2                      # sphere radius
s = 0.45e-3                    # bond spacing (rest length)
rho = 7850.0                   # steel density
L_spine = 12.27e-3
L_leg = 5.78e-3
A = math.pi * d**2 / 4
m = rho * A * (L_spine + 2 * L_leg)   # staple mass
ms = m / 54                           # sphere mass
g = 9.81
E = 1e8 * m * g / L_spine**2
nu = 0.3
G = E / (2 * (1 + nu))
I = math.pi * d**4 / 64
J = 2 * I
k_r = E * A / s
k_s = G * A / s
k_b = E * I / s
k_t = G * J / s
dt = 2e-5 * math.sqrt(L_spine / g)
inertia = 0.4 * ms * r**2             # solid sphere (LAMMPS uses 0.4 m r^2)

# contact effective quantities (two identical spheres)
E_star = E / (2 * (1 - nu**2))
R_star = r / 2
m_star = ms / 2
G_star = G / (2 * (2 - nu))

MATERIAL = dict(
    d=d, r=r, s=s, rho=rho, staple_spine=L_spine, staple_leg=L_leg,
    staple_mass=m, sphere_mass=ms, sphere_inertia=inertia, g=g, gravity="off",
    E=E, nu=nu, G=G, A=A, I=I, J=J, k_r=k_r, k_s=k_s, k_b=k_b, k_t=k_t, dt=dt,
    E_star=E_star, R_star=R_star, m_star=m_star, G_star=G_star,
)


def tsuji_alpha(e):
    """Tsuji et al. (1992) polynomial, the one LAMMPS uses for `damping tsuji`."""
    return (1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3
            + 27.467 * e**4 - 18.022 * e**5 + 4.8218 * e**6)


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def quat_axis_angle(axis, theta):
    a = unit(axis)
    return np.r_[math.cos(theta / 2), math.sin(theta / 2) * a]


def f(x):
    """Exact (round-trip) text for a float in a LAMMPS input line."""
    return repr(float(x))


# ----------------------------------------------------------------------------
# LAMMPS wrapper that records every command
# ----------------------------------------------------------------------------
class Sim:
    KEYS = [("x", "x"), ("v", "v"), ("quat", "quat"), ("omega", "omega"),
            ("f", "f"), ("torque", "torque")]

    def __init__(self):
        self.lmp = lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
        self.lines = []
        self.frames = []

    def cmd(self, text):
        for line in text.strip().splitlines():
            line = line.strip()
            if not line:
                continue
            self.lines.append(line)
            self.lmp.command(line)

    def step(self):
        return int(self.lmp.extract_global("ntimestep"))

    def arrays(self):
        n = self.lmp.get_natoms()
        ids = np.array(self.lmp.numpy.extract_atom("id")[:n])
        order = np.argsort(ids)
        out = {}
        for key, name in self.KEYS:
            out[key] = np.array(self.lmp.numpy.extract_atom(name)[:n])[order]
        return out

    def frame(self):
        a = self.arrays()
        fr = {"step": self.step()}
        for key, _ in self.KEYS:
            fr[key] = a[key].tolist()
        return fr

    def record(self):
        fr = self.frame()
        if not self.frames or self.frames[-1]["step"] != fr["step"]:
            self.frames.append(fr)
        return fr

    def run(self, n, first=False):
        if first:
            self.cmd(f"run {n}")
        else:
            self.cmd(f"run {n} pre no post no")

    def input_text(self):
        """The commands as a replayable LAMMPS input: runs of identical
        consecutive commands become a LAMMPS loop.  (Frames were read through
        the python module between runs; add dump commands to capture them when
        replaying with the lmp executable.)"""
        out, prev, count, nloop = [], None, 0, 0

        def flush():
            nonlocal nloop
            if prev is None:
                return
            if count == 1:
                out.append(prev)
            else:
                nloop += 1
                out.extend([f"variable rep{nloop} loop {count}",
                            f"label rep{nloop}",
                            prev,
                            f"next rep{nloop}",
                            f"jump SELF rep{nloop}"])

        for line in self.lines:
            if line == prev:
                count += 1
                continue
            flush()
            prev, count = line, 1
        flush()
        return "\n".join(out) + "\n"

    def close(self):
        self.lmp.close()


# ----------------------------------------------------------------------------
# Bond cases (bond_style bpm/rotational)
# ----------------------------------------------------------------------------
def bond_setup(sim, gammas=(0.0, 0.0, 0.0, 0.0)):
    Lb = 20 * s
    gn, gs, gr, gt = gammas
    big = 1e30  # critical values: irrelevant with "break no"
    sim.cmd(f"""
units si
atom_style bpm/sphere
dimension 3
boundary f f f
newton on off
comm_modify vel yes
atom_modify map array sort 0 0
region box block {f(-Lb)} {f(Lb)} {f(-Lb)} {f(Lb)} {f(-Lb)} {f(Lb)}
create_box 1 box bond/types 1 extra/bond/per/atom 2 extra/special/per/atom 2
create_atoms 1 single 0.0 0.0 0.0
create_atoms 1 single {f(s)} 0.0 0.0
set atom * diameter {f(d)}
set atom * mass {f(ms)}
set atom * mol 1
pair_style zero {f(d)}
pair_coeff * *
special_bonds lj 0 1 1 coul 1 1 1
bond_style bpm/rotational break no smooth no
bond_coeff 1 {f(k_r)} {f(k_s)} {f(k_t)} {f(k_b)} {big} {big} {big} {big} {f(gn)} {f(gs)} {f(gr)} {f(gt)}
create_bonds single/bond 1 1 2
neighbor {f(0.2 * d)} bin
fix integ all nve/bpm/sphere
timestep {f(dt)}
""")
    # store the reference state (rest configuration)
    sim.run(0, first=True)
    rest = sim.arrays()
    return float(np.abs(rest["f"]).max()), float(np.abs(rest["torque"]).max())


def set_quat_cmd(atom, axis, theta):
    a = unit(axis)
    return f"set atom {atom} quat {f(a[0])} {f(a[1])} {f(a[2])} {f(math.degrees(theta))}"


def bond_case(name, perturb, gammas=(0.0, 0.0, 0.0, 0.0), nsteps=400, every=10):
    sim = Sim()
    rest_f, rest_t = bond_setup(sim, gammas)
    sim.cmd("\n".join(perturb))
    sim.run(0, first=True)
    sim.record()
    for _ in range(nsteps // every):
        sim.run(every)
        sim.record()
    case = dict(name=name, dt=dt,
                params=dict(k_r=k_r, k_s=k_s, k_t=k_t, k_b=k_b,
                            gamma_n=gammas[0], gamma_s=gammas[1],
                            gamma_r=gammas[2], gamma_t=gammas[3],
                            r0=s, radius=r, mass=ms,
                            bond_coeff_order="k_r k_s k_t k_b Fr_c Fs_c Tt_c Tb_c gamma_n gamma_s gamma_r gamma_t",
                            perturbation=perturb),
                lammps_input=sim.input_text(), frames=sim.frames,
                derived=dict(rest_state_max_abs_force=rest_f,
                             rest_state_max_abs_torque=rest_t))
    sim.close()
    return case


def bond_cases():
    eps = 1e-3
    th = 1e-3
    cases = []

    # B1 axial
    c = bond_case("B1_axial", [f"set atom 2 x {f(s + eps * s)}"])
    f0 = np.array(c["frames"][0]["f"]); t0 = np.array(c["frames"][0]["torque"])
    c["derived"].update(
        delta=eps * s,
        F2x_over_kr_delta=f0[1, 0] / (k_r * eps * s),
        F1x_over_kr_delta=f0[0, 0] / (k_r * eps * s),
        max_abs_torque=float(np.abs(t0).max()),
        note="F on atom 2 = -k_r*(|r|-r0) along bond; ratio -1 means restoring with k_r exactly")
    cases.append(c)

    # B2 shear
    c = bond_case("B2_shear", [f"set atom 2 y {f(eps * s)}"])
    f0 = np.array(c["frames"][0]["f"]); t0 = np.array(c["frames"][0]["torque"])
    dy = eps * s
    rlen = math.hypot(s, dy)
    gam = math.atan2(dy, s)
    # decompose force on atom 2 into bond-axial and perpendicular parts
    rhat = np.array([s, dy, 0.0]) / rlen
    F2 = f0[1]
    Fax = F2 @ rhat
    Fperp = F2 - Fax * rhat
    c["derived"].update(
        delta=dy,
        F2y_over_ks_delta=F2[1] / (k_s * dy),
        F2x=F2[0],
        Fperp_over_ks_rlen_gamma=np.linalg.norm(Fperp) / (k_s * rlen * gam),
        Faxial_over_kr_dlen=-Fax / (k_r * (rlen - s)),
        T1z_over_ks_delta_half_r0=t0[0, 2] / (k_s * dy * s / 2),
        T2z_over_ks_delta_half_r0=t0[1, 2] / (k_s * dy * s / 2),
        T_over_half_rlen_Fperp=[t0[0, 2] / (0.5 * rlen * np.linalg.norm(Fperp)),
                                t0[1, 2] / (0.5 * rlen * np.linalg.norm(Fperp))],
        note="shear force = k_s*|r|*gamma (gamma = angle between current and reference bond "
             "direction); each atom gets torque +0.5*|r|*F_s (same sign on both atoms); "
             "lever arm is half the bond length, not the sphere radius (checked with d != s)")
    cases.append(c)

    # B3 bend (rotate atom 2 about z)
    c = bond_case("B3_bend", [set_quat_cmd(2, (0, 0, 1), th)])
    f0 = np.array(c["frames"][0]["f"]); t0 = np.array(c["frames"][0]["torque"])
    Fs_rot = 0.5 * k_s * s * th            # shear force induced by relative rotation
    Ts_rot = 0.25 * k_s * s * s * th       # its torque on each atom
    c["derived"].update(
        angle=th,
        T1z_over_kb_theta=t0[0, 2] / (k_b * th),
        T2z_over_kb_theta=t0[1, 2] / (k_b * th),
        F2y_over_half_ks_r0_theta=f0[1, 1] / Fs_rot,
        T1z_minus_shear_over_kb_theta=(t0[0, 2] + Ts_rot) / (k_b * th),
        T2z_minus_shear_over_kb_theta=(t0[1, 2] + Ts_rot) / (k_b * th),
        note="relative rotation theta gives bending torque k_b*theta (restoring on the rotated "
             "atom, opposite on the other) PLUS a shear force 0.5*k_s*r0*theta and a shear torque "
             "-0.25*k_s*r0^2*theta on BOTH atoms")
    cases.append(c)

    # B3b bend by rotating atom 1 instead (frame-symmetry check)
    c = bond_case("B3b_bend_atom1", [set_quat_cmd(1, (0, 0, 1), th)])
    f0 = np.array(c["frames"][0]["f"]); t0 = np.array(c["frames"][0]["torque"])
    c["derived"].update(
        angle=th,
        T1z_over_kb_theta=t0[0, 2] / (k_b * th),
        T2z_over_kb_theta=t0[1, 2] / (k_b * th),
        F2y_over_half_ks_r0_theta=f0[1, 1] / Fs_rot,
        T1z_minus_shear_over_kb_theta=(t0[0, 2] + Ts_rot) / (k_b * th),
        T2z_minus_shear_over_kb_theta=(t0[1, 2] + Ts_rot) / (k_b * th))
    cases.append(c)

    # B4 twist (rotate atom 2 about x)
    c = bond_case("B4_twist", [set_quat_cmd(2, (1, 0, 0), th)])
    f0 = np.array(c["frames"][0]["f"]); t0 = np.array(c["frames"][0]["torque"])
    c["derived"].update(
        angle=th,
        T1x_over_kt_theta=t0[0, 0] / (k_t * th),
        T2x_over_kt_theta=t0[1, 0] / (k_t * th),
        max_abs_force=float(np.abs(f0).max()))
    cases.append(c)

    # B5 general / B6 damped
    a1, th1 = (0.2, 0.9, -0.4), 1.3e-3
    a2, th2 = (-0.6, 0.3, 0.74), 0.8e-3
    dx = np.array([0.7, -0.4, 0.5]) * eps * s
    general = [
        f"set atom 2 x {f(s + dx[0])} y {f(dx[1])} z {f(dx[2])}",
        set_quat_cmd(1, a1, th1),
        set_quat_cmd(2, a2, th2),
        "set atom 1 vx 0.01 vy -0.02 vz 0.015",
        "set atom 2 vx -0.01 vy 0.005 vz 0.02",
        "set atom 1 omega 3.0 -2.0 5.0",
        "set atom 2 omega -4.0 1.0 2.0",
    ]
    c = bond_case("B5_general", general)
    c["derived"]["intended_quat1"] = quat_axis_angle(a1, th1).tolist()
    c["derived"]["intended_quat2"] = quat_axis_angle(a2, th2).tolist()
    cases.append(c)

    # damping: zeta ~ 0.3 (axial), 0.2 (shear), ~0.1-0.2 (bend/twist), using
    # m_eff = m_s/2, I_eff = I_s/2 for the relative modes.
    gammas = damping_gammas()
    c = bond_case("B6_damped", general, gammas=gammas)
    c["derived"]["gamma_choice"] = gammas_note()
    cases.append(c)
    return cases


ZETA_B6 = 0.02


def damping_gammas():
    """Gammas giving a damping ratio ZETA_B6 for each relative mode, using the
    damping laws measured in bond_conventions():
      axial   F = -gamma_n * v_n              (m_eff = m_s/2, k_r)
      shear   F = -gamma_s * v_t(midpoint)    (m_eff = m_s/2, k_s)
      bending T = -gamma_r * (|r|/2) * dw_perp (I_eff = I_s/2, k_b)
      twist   T = -gamma_t * (1/2) * dw_par    (I_eff = I_s/2, k_t)"""
    z = ZETA_B6
    meff = ms / 2
    ieff = inertia / 2
    gn = z * 2 * math.sqrt(k_r * meff)
    gs = z * 2 * math.sqrt(k_s * meff)
    gr = z * 2 * math.sqrt(k_b * ieff) / (s / 2)
    gt = z * 2 * math.sqrt(k_t * ieff) / 0.5
    return (gn, gs, gr, gt)


def gammas_note():
    return (f"damping ratio zeta={ZETA_B6} per mode: gamma_n = 2*zeta*sqrt(k_r*m_s/2), "
            "gamma_s = 2*zeta*sqrt(k_s*m_s/2), gamma_r = 2*zeta*sqrt(k_b*I_s/2)/(r0/2), "
            "gamma_t = 2*zeta*sqrt(k_t*I_s/2)/0.5 (I_s = 0.4 m_s r^2); see bond conventions for the laws")


def bond_conventions():
    """Response of the rest-state bond to unit-ish relative velocities with one
    gamma = 1 at a time (run 0, so only the damping part acts)."""
    rows = []
    for gam, lab in (((1.0, 0, 0, 0), "gamma_n"), ((0, 1.0, 0, 0), "gamma_s"),
                     ((0, 0, 1.0, 0), "gamma_r"), ((0, 0, 0, 1.0), "gamma_t")):
        for vw in ("set atom 2 vx 0.01", "set atom 2 vy 0.01",
                   "set atom 2 omega 0.0 0.0 10.0", "set atom 2 omega 10.0 0.0 0.0"):
            sim = Sim()
            bond_setup(sim, gam)
            sim.cmd(vw)
            sim.run(0, first=True)
            a = sim.arrays()
            sim.close()
            rows.append(dict(gamma_set_to_1=lab, velocity=vw, f1=a["f"][0].tolist(), f2=a["f"][1].tolist(),
                             t1=a["torque"][0].tolist(), t2=a["torque"][1].tolist()))
    return dict(
        rows=rows,
        formulas=dict(
            normal="F_2 = -gamma_n * ((v2-v1).rhat) rhat",
            shear="F_2 = -gamma_s * v_t, v_t = tangential part of the relative velocity of the two contact points "
                  "at the bond midpoint (v2 + w2 x (-r/2)) - (v1 + w1 x (r/2)), r = x2 - x1; each atom i also gets torque "
                  "c_i x F_i with c_i the vector from atom i to the bond midpoint",
            rolling="T_1 = +gamma_r * (|r|/2) * (w2-w1)_perp, T_2 = -T_1 (no force)",
            twisting="T_1 = +gamma_t * (1/2) * (w2-w1)_par, T_2 = -T_1",
        ))


# ----------------------------------------------------------------------------
# Contact cases (pair_style granular / fix wall/gran granular)
# ----------------------------------------------------------------------------
def law(e, kt, xgt, mu, tangential="linear_history"):
    kt_s = "NULL" if kt is None else f(kt)
    return (f"hertz/material {f(E)} {f(e)} {f(nu)} tangential {tangential} "
            f"{kt_s} {f(xgt)} {f(mu)} damping tsuji")


def contact_setup(sim, lawstr, pos, wall=False):
    Lb = 20 * d
    sim.cmd(f"""
units si
atom_style bpm/sphere
dimension 3
boundary f f f
newton on
comm_modify vel yes
atom_modify map array sort 0 0
region box block {f(-Lb)} {f(Lb)} {f(-Lb)} {f(Lb)} {f(-Lb)} {f(Lb)}
create_box 1 box
""")
    for p in pos:
        sim.cmd(f"create_atoms 1 single {f(p[0])} {f(p[1])} {f(p[2])}")
    sim.cmd(f"""
set atom * diameter {f(d)}
set atom * mass {f(ms)}
""")
    for i in range(len(pos)):
        sim.cmd(f"set atom {i + 1} mol {i + 1}")
    sim.cmd(f"""
pair_style granular
pair_coeff * * {lawstr}
neighbor {f(0.2 * d)} bin
fix integ all nve/bpm/sphere
timestep {f(dt)}
""")
    if wall:
        sim.cmd(f"fix floor all wall/gran granular {lawstr} zplane 0.0 NULL")


def set_vel(sim, atom, v=None, w=None):
    if v is not None:
        sim.cmd(f"set atom {atom} vx {f(v[0])} vy {f(v[1])} vz {f(v[2])}")
    if w is not None:
        sim.cmd(f"set atom {atom} omega {f(w[0])} {f(w[1])} {f(w[2])}")


def overlap_pair(a):
    return 2 * r - np.linalg.norm(a["x"][1] - a["x"][0])


def overlap_wall(a):
    return r - a["x"][0, 2]


def run_contact(sim, overlap_fn, max_steps=4000, after=20, every=10):
    """Step one at a time, record every step while in contact (plus the step
    before and after), every `every` steps otherwise. Stops `after` steps after
    separation."""
    sim.run(0, first=True)
    sim.record()
    prev = sim.frame()
    in_contact_steps = []
    started = ended = None
    while sim.step() < max_steps:
        sim.run(1)
        a = sim.arrays()
        dl = overlap_fn(a)
        st = sim.step()
        if dl > 0:
            if started is None:
                started = st
                if prev["step"] != sim.frames[-1]["step"]:
                    sim.frames.append(prev)
            in_contact_steps.append(st)
            sim.record()
        else:
            if started is not None and ended is None:
                ended = st
                sim.record()
            elif st % every == 0:
                sim.record()
            if ended is not None and st >= ended + after:
                break
        prev = sim.frame()
    sim.record()
    return in_contact_steps, started, ended


def contact_params(e, kt, xgt, mu, tangential="linear_history"):
    return dict(normal="hertz/material", E=E, e=e, nu=nu, tangential=tangential,
                k_t=kt, x_gamma_t=xgt, mu=mu, damping="tsuji",
                radius=r, mass=ms, tsuji_alpha=tsuji_alpha(e),
                E_star=E_star, R_star=R_star, m_star=m_star, G_star=G_star)


def c1_cases():
    cases = []
    for dr in (1e-3, 1e-2, 5e-2):
        delta = dr * r
        sim = Sim()
        contact_setup(sim, law(0.5, 1000.0, 1.0, 0.3), [(0, 0, 0), (2 * r - delta, 0, 0)])
        sim.run(0, first=True)
        sim.record()
        a = sim.arrays()
        Fn = a["f"][1, 0]
        hertz = (4 / 3) * E_star * math.sqrt(R_star) * delta**1.5
        cases.append(dict(
            name=f"C1_hertz_static_{dr:g}", dt=dt,
            params=dict(contact_params(0.5, 1000.0, 1.0, 0.3), delta=delta, delta_over_r=dr),
            lammps_input=sim.input_text(), frames=sim.frames,
            derived=dict(Fn=Fn, hertz_formula=hertz, ratio=Fn / hertz,
                         formula="(4/3)*E_star*sqrt(R_star)*delta^1.5, E_star=E/(2(1-nu^2)), R_star=r/2")))
        sim.close()
    return cases


def c2_cases():
    cases = []
    kt = 8 * G_star * a_ref()
    for e in (1.0, 0.5, 0.8):
        sim = Sim()
        gap = 1e-3 * r
        contact_setup(sim, law(e, kt, 1.0, 0.3), [(0, 0, 0), (2 * r + gap, 0, 0)])
        set_vel(sim, 1, (0.1, 0, 0))
        set_vel(sim, 2, (-0.1, 0, 0))
        steps, started, ended = run_contact(sim, overlap_pair)
        fin = sim.arrays()
        vrel_out = fin["v"][1, 0] - fin["v"][0, 0]
        max_ov = max(overlap_pair({"x": np.array(fr["x"])}) for fr in sim.frames)
        # elastic Hertz estimates (e=1)
        vin = 0.2
        dmax = (15 * m_star * vin**2 / (16 * E_star * math.sqrt(R_star)))**0.4
        tc = 2.868 * (m_star**2 / (R_star * E_star**2 * vin))**0.2
        cases.append(dict(
            name=f"C2_headon_e{e:g}", dt=dt,
            params=dict(contact_params(e, kt, 1.0, 0.3), gap=gap, v1=[0.1, 0, 0], v2=[-0.1, 0, 0]),
            lammps_input=sim.input_text(), frames=sim.frames,
            derived=dict(
                contact_steps=len(steps), first_contact_step=started, separation_step=ended,
                contact_duration=len(steps) * dt,
                hertz_elastic_duration_estimate=tc, hertz_elastic_max_overlap_estimate=dmax,
                max_overlap_recorded=max_ov,
                v_rel_in=vin, v_rel_out=vrel_out, effective_restitution=vrel_out / vin,
                note="contact_steps counts steps whose post-step positions overlap; "
                     "restitution = (v2x-v1x)_final / 0.2")))
        sim.close()
    return cases


def a_ref():
    """Contact radius at the elastic Hertz max overlap for v_rel = 0.2 m/s."""
    vin = 0.2
    dmax = (15 * m_star * vin**2 / (16 * E_star * math.sqrt(R_star)))**0.4
    return math.sqrt(R_star * dmax)


def tangential_analysis(frames, pair, mu, lever):
    """Per-frame normal/tangential split (pair: two atoms; else wall)."""
    rows = []
    for fr in frames:
        x = np.array(fr["x"]); F = np.array(fr["f"]); T = np.array(fr["torque"])
        if pair:
            dvec = x[1] - x[0]
            dist = np.linalg.norm(dvec)
            n = dvec / dist
            dl = 2 * r - dist
            F2 = F[1]
        else:
            n = np.array([0, 0, 1.0])
            dl = r - x[0, 2]
            F2 = F[0]
        if dl <= 0:
            continue
        Fn = F2 @ n
        Ft = F2 - Fn * n
        ft = np.linalg.norm(Ft)
        row = dict(step=fr["step"], overlap=dl, Fn=Fn, Ft=ft,
                   Ft_over_mu_Fn=ft / (mu * abs(Fn)) if Fn != 0 else None)
        if ft > 0:
            Tm = np.linalg.norm(T[1] if pair else T[0])
            row["torque_over_Ft_over_r"] = Tm / ft / r
            row["lever_r_minus_half_overlap_over_r"] = (r - dl / 2) / r
        rows.append(row)
    return rows


def c3_cases():
    cases = []
    aR = a_ref()
    kt = 8 * G_star * aR
    for tang, ktv, tag in (("linear_history", kt, "C3_oblique_friction"),
                           ("mindlin", None, "C3b_oblique_friction_mindlin")):
        sim = Sim()
        gap = 1e-3 * r
        e, mu, xgt = 0.5, 0.3, 1.0
        contact_setup(sim, law(e, ktv, xgt, mu, tangential=tang), [(0, 0, 0), (2 * r + gap, 0, 0)])
        set_vel(sim, 1, (0, 0, 0), (0, 0, 50.0))
        set_vel(sim, 2, (-0.2, 0.3, 0.1), (10.0, 0, -20.0))
        steps, started, ended = run_contact(sim, overlap_pair)
        rows = tangential_analysis(sim.frames, True, mu, None)
        sliding = [rw["step"] for rw in rows if rw["Ft_over_mu_Fn"] is not None and abs(rw["Ft_over_mu_Fn"] - 1) < 1e-9]
        params = contact_params(e, ktv if ktv is not None else "NULL", xgt, mu, tangential=tang)
        if ktv is not None:
            params["k_t_choice"] = ("k_t = 8*G_star*a_ref, a_ref = sqrt(R_star*delta_max), delta_max = elastic Hertz "
                                    "max overlap at v_n = 0.2 m/s; linear_history k_t is NOT scaled by a in LAMMPS")
            params["a_ref"] = aR
        else:
            params["k_t_choice"] = "mindlin NULL: LAMMPS computes k_t = 8*G_eff*a each step"
        params.update(gap=gap, v1=[0, 0, 0], v2=[-0.2, 0.3, 0.1], omega1=[0, 0, 50.0], omega2=[10.0, 0, -20.0])
        cases.append(dict(
            name=tag, dt=dt, params=params,
            lammps_input=sim.input_text(), frames=sim.frames,
            derived=dict(contact_steps=len(steps), first_contact_step=started,
                         separation_step=ended, contact_duration=len(steps) * dt,
                         sliding_steps=sliding, per_frame=rows)))
        sim.close()
    return cases


def c4_case():
    aR = a_ref()
    kt = 8 * G_star * aR
    e, mu, xgt = 0.5, 0.3, 1.0
    sim = Sim()
    gap = 1e-3 * r
    contact_setup(sim, law(e, kt, xgt, mu), [(0, 0, r + gap)], wall=True)
    set_vel(sim, 1, (0.2, 0, -0.2), (0, 30.0, 0))
    steps, started, ended = run_contact(sim, overlap_wall)
    rows = tangential_analysis(sim.frames, False, mu, None)
    fin = sim.arrays()
    params = dict(contact_params(e, kt, xgt, mu), gap=gap, v=[0.2, 0, -0.2], omega=[0, 30.0, 0],
                  wall="fix wall/gran granular <same law> zplane 0.0 NULL")
    case = dict(name="C4_sphere_plane", dt=dt, params=params,
                lammps_input=sim.input_text(), frames=sim.frames,
                derived=dict(contact_steps=len(steps), first_contact_step=started,
                             separation_step=ended, contact_duration=len(steps) * dt,
                             effective_restitution_normal=fin["v"][0, 2] / 0.2,
                             v_final=fin["v"][0].tolist(), omega_final=fin["omega"][0].tolist(),
                             per_frame=rows))
    sim.close()
    return case


# ----------------------------------------------------------------------------
# Convention probes (small static / one-step experiments)
# ----------------------------------------------------------------------------
def probe(lawstr, pos, vels=(), wall=False, nrun=0):
    sim = Sim()
    contact_setup(sim, lawstr, pos, wall=wall)
    for i, (v, w) in enumerate(vels):
        set_vel(sim, i + 1, v, w)
    sim.run(0, first=True)
    if nrun:
        sim.run(nrun)
    a = sim.arrays()
    sim.close()
    return a


def split(a, pair=True):
    x = a["x"]
    if pair:
        dvec = x[1] - x[0]; dist = np.linalg.norm(dvec); n = dvec / dist; dl = 2 * r - dist; F = a["f"][1]
    else:
        n = np.array([0, 0, 1.0]); dl = r - x[0, 2]; F = a["f"][0]
    Fn = F @ n
    return dl, Fn, F - Fn * n


def conventions():
    out = {}
    # 1. tsuji normal damping: eta_n = alpha(e)*sqrt(m_star * k), which k?
    rows = []
    for e in (0.5, 0.8, 1.0):
        for dr in (1e-3, 1e-2):
            de = dr * r; vn = 0.01
            lw = law(e, 1000.0, 0.0, 0.3)
            a0 = probe(lw, [(0, 0, 0), (2 * r - de, 0, 0)])
            a1 = probe(lw, [(0, 0, 0), (2 * r - de, 0, 0)], vels=[((0, 0, 0), None), ((-vn, 0, 0), None)])
            eta = (a1["f"][1, 0] - a0["f"][1, 0]) / vn
            a = math.sqrt(R_star * de)
            k_secant = (4 / 3) * E_star * a           # = F_n/delta
            k_tangent = 2 * E_star * a                # = dF_n/d delta
            rows.append(dict(e=e, delta_over_r=dr, eta_n=eta, alpha=tsuji_alpha(e),
                             ratio_secant=eta / (tsuji_alpha(e) * math.sqrt(m_star * k_secant)),
                             ratio_tangent=eta / (tsuji_alpha(e) * math.sqrt(m_star * k_tangent))))
    out["tsuji_normal_damping"] = dict(
        formula="eta_n = alpha(e)*sqrt(m_star*k_n*a), k_n*a = (4/3)*E_star*sqrt(R_star*delta) = F_el/delta; "
                "F_damp = -eta_n*v_n (can make F_n attractive near separation: limit_damping is off)",
        rows=rows)

    # 2. tangential damping: eta_t = x_gamma_t * eta_n
    rows = []
    for dr in (1e-3, 1e-2):
        de = dr * r; vt = 1e-4; e = 0.5
        lw = law(e, 1000.0, 1.0, 0.3)
        a1 = probe(lw, [(0, 0, 0), (2 * r - de, 0, 0)], vels=[((0, 0, 0), None), ((0, vt, 0), None)])
        a = math.sqrt(R_star * de)
        eta_n = tsuji_alpha(e) * math.sqrt(m_star * (4 / 3) * E_star * a)
        ft = a1["f"][1, 1]
        rows.append(dict(delta_over_r=dr, Ft=ft, eta_t_over_xgt_eta_n=-ft / vt / eta_n,
                         torque_z=a1["torque"][:, 2].tolist(),
                         lever_arm_over_r=(a1["torque"][1, 2] / -ft) / r,
                         r_minus_half_delta_over_r=(r - de / 2) / r))
    out["tangential_damping_and_lever_arm"] = dict(
        formula="F_t,damp = -x_gamma_t*eta_n*v_t (x_gamma_t = 1 here); torque_i = -(r_i - delta/2) * n x F_t",
        rows=rows)

    # 3. tangential stiffness: one step with tiny tangential velocity, no damping
    rows = []
    for tang, ktv in (("linear_history", 1000.0), ("mindlin", None)):
        for dr in (1e-3, 1e-2, 4e-2):
            de = dr * r; vt = 1e-6
            lw = law(1.0, ktv, 0.0, 0.3, tangential=tang)
            a1 = probe(lw, [(0, 0, 0), (2 * r - de, 0, 0)],
                       vels=[((0, -vt / 2, 0), None), ((0, vt / 2, 0), None)], nrun=1)
            dl, Fn, Ft = split(a1)
            keff = np.linalg.norm(Ft) / (vt * dt)
            a = math.sqrt(R_star * dl)
            row = dict(tangential=tang, delta_over_r=dr, k_eff=keff, contact_radius=a)
            if ktv is not None:
                row["k_eff_over_kt"] = keff / ktv
                row["k_eff_over_kt_a"] = keff / (ktv * a)
            else:
                row["k_eff_over_8Gstar_a"] = keff / (8 * G_star * a)
            rows.append(row)
    out["tangential_stiffness"] = dict(
        formula="linear_history: F_t = -k_t*xi (k_t used as given, NOT scaled by contact radius); "
                "mindlin NULL: k = 8*G_star*a, G_star = G/(2(2-nu))",
        rows=rows)

    # 4. Coulomb cap: which normal force
    rows = []
    for vn in (0.0, 0.05, -0.05):
        de = 1e-2 * r
        lw = law(0.5, 1000.0, 1.0, 0.3)
        a1 = probe(lw, [(0, 0, 0), (2 * r - de, 0, 0)], vels=[((0, 0, 0), None), ((-vn, 1.0, 0), None)], nrun=1)
        dl, Fn, Ft = split(a1)
        Fel = (4 / 3) * E_star * math.sqrt(R_star) * dl**1.5
        rows.append(dict(v_n=vn, Fn_total=Fn, Fn_elastic=Fel, Ft=float(np.linalg.norm(Ft)),
                         Ft_over_mu_Fn_total=float(np.linalg.norm(Ft)) / (0.3 * abs(Fn)),
                         Ft_over_mu_Fn_elastic=float(np.linalg.norm(Ft)) / (0.3 * Fel)))
    # quirk: zero history and damping force over the cap -> F_t = 0
    de = 1e-2 * r
    a0 = probe(law(0.5, 1000.0, 1.0, 0.3), [(0, 0, 0), (2 * r - de, 0, 0)],
               vels=[((0, 0, 0), None), ((0, 1.0, 0), None)])
    out["coulomb_cap"] = dict(
        formula="|F_t| <= mu*|F_n,total| with F_n,total = elastic + normal damping; when over the cap the "
                "history is rescaled so that -k*xi - eta_t*v_t has magnitude mu*|F_n,total|",
        rows=rows,
        zero_history_quirk=dict(
            Ft_y_at_run0=float(a0["f"][1, 1]),
            note="if the history is exactly zero (first contact step) and |eta_t*v_t| > mu*|F_n|, "
                 "LAMMPS returns F_t = 0 (and no torque) for that step instead of capping"))

    # 5. wall: effective radius/mass
    rows = []
    for dr in (1e-3, 1e-2):
        de = dr * r; e = 0.5; vn = 0.01
        lw = law(e, 1000.0, 0.0, 0.3)
        a0 = probe(lw, [(0, 0, r - de)], wall=True)
        a1 = probe(lw, [(0, 0, r - de)], vels=[((0, 0, -vn), None)], wall=True)
        Fn = a0["f"][0, 2]
        eta = (a1["f"][0, 2] - Fn) / vn
        a = math.sqrt(r * de)
        rows.append(dict(delta_over_r=dr, Fn=Fn,
                         Fn_over_hertz_Reff_r=Fn / ((4 / 3) * E_star * math.sqrt(r) * de**1.5),
                         eta_over_alpha_sqrt_m_kn_a=eta / (tsuji_alpha(e) * math.sqrt(ms * (4 / 3) * E_star * a))))
    out["wall"] = dict(
        formula="wall/gran granular: R_eff = r, m_eff = m_sphere, E_eff = E/(2(1-nu^2)) (wall takes the same "
                "E, nu as the particle)",
        rows=rows)
    return out


# ----------------------------------------------------------------------------
def main():
    only = set(sys.argv[1:])
    os.makedirs(OUTDIR, exist_ok=True)
    tmp = lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    version = str(tmp.version())
    tmp.close()
    print("LAMMPS version", version)
    for k, v in MATERIAL.items():
        print(f"  {k:16s} = {v!r}")

    if not only or "bond" in only:
        cases = bond_cases()
        doc = dict(lammps_version=version, units="si", material=MATERIAL,
                   bond_style="bpm/rotational break no smooth no",
                   conventions=bond_conventions(), cases=cases)
        with open(os.path.join(OUTDIR, "lammps_bond.json"), "w") as fh:
            json.dump(doc, fh, indent=None, separators=(",", ":"))
        for c in cases:
            print(c["name"], {k: v for k, v in c["derived"].items() if k != "per_frame"})

    if not only or "contact" in only:
        cases = c1_cases() + c2_cases() + c3_cases() + [c4_case()]
        conv = conventions()
        doc = dict(lammps_version=version, units="si", material=MATERIAL, conventions=conv, cases=cases)
        with open(os.path.join(OUTDIR, "lammps_contact.json"), "w") as fh:
            json.dump(doc, fh, indent=None, separators=(",", ":"))
        for c in cases:
            dv = {k: v for k, v in c["derived"].items() if k not in ("per_frame", "sliding_steps")}
            print(c["name"], dv)
            if "sliding_steps" in c["derived"]:
                print("   sliding steps:", len(c["derived"]["sliding_steps"]), "of", c["derived"]["contact_steps"])
        print(json.dumps(conv, indent=1))


if __name__ == "__main__":
    main()
