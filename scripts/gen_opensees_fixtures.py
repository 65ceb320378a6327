#!/usr/bin/env python3
"""Independent OpenSees references for dss-structure (crates/structure/tests/fixtures/).

Deterministic: no randomness except a seeded generator (numpy default_rng(2016)); running it
twice gives byte-identical files. Needs openseespy (3.7 used), numpy and scipy; openseespy needs
Debian's libblas3 and liblapack3 (`apt-get install -y libblas3 liblapack3`).

    python3 scripts/gen_opensees_fixtures.py            # writes the fixtures
    python3 scripts/gen_opensees_fixtures.py --kobe      # also prints the Kobe x0.3 comparison
                                                         # (reads $DSS_SHARED_DIR, writes nothing)
    python3 scripts/gen_opensees_fixtures.py --records   # only (d), from $DSS_SHARED_DIR

Fixtures
--------
(a) opensees_trilinear.csv — the paper's trilinear storey law under a prescribed displacement
    history with inner loops (amplitudes beyond d2, partial unloading and reloading, sign
    reversals, both 0.5 mm steps and single jumps across several branches). Columns:
    u (m), f and tangent of OpenSees `uniaxialMaterial MultiLinear` (points (d1, f1), (d2, f2),
    (1 m, f(1 m)): beyond its last point MultiLinear is perfectly plastic, so the last point is
    placed far beyond any deformation used), and f of `Parallel(Elastic k3, ElasticPP k2-k3 @ d2,
    ElasticPP k0-k2 @ d1)` (the Iwan construction). The script also checks the finding reported in
    docs/validation.md: OpenSees' MultiLinear *is* kinematic/Masing for inner loops (it equals the
    Iwan construction to round-off on this history and on 200 random ones).

(b) emulated_motion.csv — a synthetic ground motion generated here (seeded white noise, 4th-order
    Butterworth band-pass 1-8 Hz applied forwards and backwards, rise/plateau/decay envelope,
    scaled to a peak of 2.5 m/s^2, 20 s at 1 ms; it starts and ends at zero).
    emulated_opensees.csv — the paper's emulated 2-DOF structure under it, solved by OpenSees:
    node 1 (ground floor, m0 = 9885 + 114.3 kg) on a zeroLength bearing (Elastic k_p = 158.4 kN/m
    in parallel with Viscous c_p = 354.6 N s/m), node 2 (m1 = 10000 kg) on a zeroLength storey
    (the MultiLinear trilinear in parallel with Viscous c1 = 354.6 N s/m), UniformExcitation,
    Newmark 0.5 0.25, Newton, NormDispIncr 1e-12. Every 10th step: t, x0, x1 (relative, m),
    v0, v1 (m/s), storey drift (m).

(c) emulated_linear_kralpha.csv — the same structure with a *linear* storey (k1 = 158.4 kN/m)
    integrated by OpenSees' KRAlphaExplicit (rho_inf = 0.5) at 10 ms under the same motion
    resampled to 10 ms: an independent implementation of the Kolay-Ricles scheme (on a linear
    structure OpenSees' displacement interpolation of the restoring force and dss' force
    interpolation coincide). Every 5th step: t, x0, x1.

(d) opensees_records.csv (--records) — the emulated structure (as in (b)) under every shared
    ground-motion record, first column, x0.15, x0.3 and x0.6, at 1 ms and 0.5 ms, after one zero
    sample: peaks and final drift per run (see records_fixture). Where Newton fails on a step, the step is retried with
    ModifiedNewton -initial and then in 2-16 sub-steps (the count is printed).
"""

import argparse
import os
import sys

import numpy as np
import openseespy.opensees as ops
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "crates", "structure", "tests", "fixtures")

# The paper's parameters (Enokida, Stoten & Kajiwara 2016, section 2.2).
K0 = 158.4e3  # N/m, k_1n = k_p
D1, D2 = 0.015, 0.030  # m
K2R, K3R = 0.5, 0.1
C1 = 354.6  # N s/m, c_1n = c_p
M0N, M1N, MP = 9885.0, 10000.0, 114.3  # kg
DT = 1e-3
DURATION = 20.0
PEAK = 2.5  # m/s^2
SEED = 2016


def trilinear_points():
    f1 = K0 * D1
    f2 = f1 + K2R * K0 * (D2 - D1)
    d3 = 1.0
    f3 = f2 + K3R * K0 * (d3 - D2)
    return f1, f2, d3, f3


def material_path(cmds, tag, path):
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    for c in cmds:
        ops.uniaxialMaterial(*c)
    ops.testUniaxialMaterial(tag)
    out = np.empty((len(path), 2))
    for i, u in enumerate(path):
        ops.setStrain(float(u))
        out[i] = (ops.getStress(), ops.getTangent())
    return out


def multilinear_cmds():
    f1, f2, d3, f3 = trilinear_points()
    return [("MultiLinear", 1, D1, f1, D2, f2, d3, f3)]


def parallel_cmds():
    k2, k3 = K2R * K0, K3R * K0
    return [
        ("Elastic", 11, k3),
        ("ElasticPP", 12, k2 - k3, D2),
        ("ElasticPP", 13, K0 - k2, D1),
        ("Parallel", 14, 11, 12, 13),
    ]


def trilinear_history():
    """Corner points (m) joined by 0.5 mm steps, then single jumps across branches."""
    corners = [0.0, 0.040, 0.020, 0.035, 0.005, 0.045, -0.010, 0.000, -0.050, -0.020,
               -0.035, 0.060, 0.030, 0.045, -0.005, 0.075, 0.050, 0.065, -0.070, -0.040,
               -0.060, 0.0]
    path = []
    for a, b in zip(corners[:-1], corners[1:]):
        n = max(1, int(round(abs(b - a) / 0.0005)))
        path.extend(np.linspace(a, b, n + 1)[1:])
    # Jumps: each sample a new target, several branches apart.
    path.extend([0.05, -0.02, 0.01, -0.08, 0.0, 0.03, 0.012, 0.09, -0.09, 0.0])
    return np.array(path)


def check_masing(rng):
    """Max |MultiLinear - Parallel| over random histories (the reported finding)."""
    worst = 0.0
    for _ in range(200):
        path = np.cumsum(rng.normal(0.0, 0.02, 60))
        ml = material_path(multilinear_cmds(), 1, path)
        par = material_path(parallel_cmds(), 14, path)
        worst = max(worst, float(np.max(np.abs(ml[:, 0] - par[:, 0]))))
    return worst


def synthetic_motion(rng):
    n = int(round(DURATION / DT)) + 1
    t = np.arange(n) * DT
    noise = rng.standard_normal(n)
    sos = signal.butter(4, [1.0, 8.0], btype="bandpass", fs=1.0 / DT, output="sos")
    a = signal.sosfiltfilt(sos, noise)
    # Envelope: quadratic rise to 1 s, plateau to 4 s, exponential decay (2 s), forced to 0 at
    # the ends. (With energy down to 0.3 Hz and a longer plateau the weak superstructure drifts
    # by a metre; this choice gives a peak drift of ~58 mm, well beyond d2 = 30 mm, like the
    # paper's Kobe x0.3 test.)
    env = np.where(t < 1.0, t ** 2, np.where(t < 4.0, 1.0, np.exp(-(t - 4.0) / 2.0)))
    taper = np.clip((DURATION - t) / 1.0, 0.0, 1.0)
    a = a * env * taper
    a[0] = 0.0
    a[-1] = 0.0
    return t, a * PEAK / np.max(np.abs(a))


def emulated_opensees(ag, dt, linear_storey=False, integrator=("Newmark", 0.5, 0.25),
                      every=10):
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.node(1, 0.0)
    ops.node(2, 0.0)
    ops.fix(0, 1)
    ops.mass(1, M0N + MP)
    ops.mass(2, M1N)
    ops.uniaxialMaterial("Elastic", 1, K0)
    ops.uniaxialMaterial("Viscous", 2, C1, 1.0)
    ops.uniaxialMaterial("Parallel", 3, 1, 2)
    if linear_storey:
        ops.uniaxialMaterial("Elastic", 4, K0)
    else:
        f1, f2, d3, f3 = trilinear_points()
        ops.uniaxialMaterial("MultiLinear", 4, D1, f1, D2, f2, d3, f3)
    ops.uniaxialMaterial("Viscous", 5, C1, 1.0)
    ops.uniaxialMaterial("Parallel", 6, 4, 5)
    ops.element("zeroLength", 1, 0, 1, "-mat", 3, "-dir", 1, "-doRayleigh", 0)
    ops.element("zeroLength", 2, 1, 2, "-mat", 6, "-dir", 1, "-doRayleigh", 0)
    ops.timeSeries("Path", 1, "-dt", dt, "-values", *[float(v) for v in ag])
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    if integrator[0] == "Newmark":
        ops.test("NormDispIncr", 1e-12, 50)
        ops.algorithm("Newton")
    else:
        ops.algorithm("Linear")
    ops.integrator(*integrator)
    ops.analysis("Transient")
    rows = [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]
    for k in range(1, len(ag)):
        if ops.analyze(1, dt) != 0 and not retry_step(dt, integrator):
            sys.exit(f"OpenSees failed at step {k}")
        if k % every == 0:
            x0, x1 = ops.nodeDisp(1, 1), ops.nodeDisp(2, 1)
            v0, v1 = ops.nodeVel(1, 1), ops.nodeVel(2, 1)
            rows.append((k * dt, x0, x1, v0, v1, x1 - x0))
    return np.array(rows)


def retry_step(dt, integrator):
    """The usual OpenSees fallbacks for a step Newton did not converge on: ModifiedNewton with the
    initial tangent, then the step in 2, 4, 8, 16 sub-steps. True if one of them converged."""
    if integrator[0] != "Newmark":
        return False
    ok = False
    ops.algorithm("ModifiedNewton", "-initial")
    ops.test("NormDispIncr", 1e-12, 200)
    if ops.analyze(1, dt) == 0:
        ok = True
    else:
        ops.algorithm("Newton")
        for n in (2, 4, 8, 16):
            if ops.analyze(n, dt / n) == 0:
                ok = True
                break
    ops.algorithm("Newton")
    ops.test("NormDispIncr", 1e-12, 50)
    RETRIES[0] += 1
    return ok


RETRIES = [0]


def write(name, header, rows, fmt="%.17g"):
    path = os.path.join(OUT, name)
    np.savetxt(path, rows, delimiter=",", header=header, comments="# ", fmt=fmt)
    print(f"wrote {os.path.relpath(path)} ({len(rows)} rows)")


def kobe_comparison():
    shared = os.environ.get("DSS_SHARED_DIR")
    if not shared:
        print("DSS_SHARED_DIR not set: skipping the Kobe comparison")
        return
    path = os.path.join(shared, "ground-motions", "kobe.txt")
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("%")]
    a = 0.3 * 0.01 * np.array([float(r[0]) for r in rows])  # cm/s^2 -> m/s^2, x0.3
    t5 = np.arange(len(a)) * 0.005
    t1 = np.arange(0.0, t5[-1] + 1e-12, DT)
    ag = np.interp(t1, t5, a)
    res = emulated_opensees(ag, DT, every=1)
    print(f"Kobe x0.3 (peak {np.max(np.abs(ag)):.4f} m/s^2), OpenSees Newmark at 1 ms:")
    print(f"  peak x0 {np.max(np.abs(res[:, 1])) * 1e3:.4f} mm, "
          f"peak x1 {np.max(np.abs(res[:, 2])) * 1e3:.4f} mm, "
          f"peak drift {np.max(np.abs(res[:, 5])) * 1e3:.4f} mm")


RECORDS = ["elcentro", "erzikan", "jiji", "kobe", "rinaldi", "sylmar"]
RECORD_SCALES = [0.15, 0.3, 0.6]
RECORD_DTS = [1e-3, 5e-4]


def record_1st_column(shared, name):
    """First column of a shared record, cm/s^2 -> m/s^2, at its 5 ms sample time."""
    path = os.path.join(shared, "ground-motions", f"{name}.txt")
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("%")]
    return 0.01 * np.array([float(r[0]) for r in rows])


def records_fixture():
    """(d) opensees_records.csv: the emulated structure under every shared record (first
    column), scaled by 0.15, 0.3 and 0.6, at 1 ms and 0.5 ms (linear interpolation from 5 ms,
    as OpenSees' Path series does), preceded by one zero sample (OpenSees starts from rest with
    a = 0, dss from the equation of motion at t = 0: for El Centro, Erzincan and Chi-Chi, whose
    first samples are not zero, the two starts differ by O(dt)). One row per run: peaks of x0, x1 and the drift, and the drift
    left at the end of the record (the permanent set, sensitive to the whole yielding history).
    Reads $DSS_SHARED_DIR; the records themselves are not copied."""
    shared = os.environ.get("DSS_SHARED_DIR")
    if not shared:
        sys.exit("--records needs DSS_SHARED_DIR (the shared ground-motion records)")
    out = []
    for name in RECORDS:
        a5 = record_1st_column(shared, name)
        t5 = np.arange(len(a5)) * 0.005
        for scale in RECORD_SCALES:
            for dt in RECORD_DTS:
                n = int(round(t5[-1] / dt)) + 1
                # A zero sample first: OpenSees starts from a = 0, dss in equilibrium with the
                # first load; with a record that starts at zero both start alike.
                ag = np.concatenate([[0.0], np.interp(np.arange(n) * dt, t5, scale * a5)])
                before = RETRIES[0]
                res = emulated_opensees(ag, dt, every=1)
                peaks = np.max(np.abs(res[:, 1:]), axis=0)
                out.append((name, 1, scale, dt, len(ag), peaks[0], peaks[1], peaks[4],
                            res[-1, 5]))
                print(f"{name} x{scale} at {dt * 1e3:g} ms: peak drift {peaks[4] * 1e3:.3f} mm, "
                      f"final drift {res[-1, 5] * 1e3:.3f} mm, {RETRIES[0] - before} retried steps")
    path = os.path.join(OUT, "opensees_records.csv")
    with open(path, "w") as f:
        f.write("record,column,scale,dt_s,samples,peak_x0_m,peak_x1_m,peak_drift_m,"
                "final_drift_m\n")
        for r in out:
            f.write(f"{r[0]},{r[1]},{r[2]:g},{r[3]:g},{r[4]},"
                    + ",".join(f"{v:.17g}" for v in r[5:]) + "\n")
    print(f"wrote {os.path.relpath(path)} ({len(out)} rows)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kobe", action="store_true", help="also run the Kobe x0.3 comparison")
    ap.add_argument("--records", action="store_true",
                    help="only write opensees_records.csv (needs $DSS_SHARED_DIR)")
    args = ap.parse_args()
    if args.records:
        records_fixture()
        return
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(SEED)

    # (a)
    path = trilinear_history()
    ml = material_path(multilinear_cmds(), 1, path)
    par = material_path(parallel_cmds(), 14, path)
    diff = float(np.max(np.abs(ml[:, 0] - par[:, 0])))
    worst = check_masing(rng)
    print(f"MultiLinear vs Parallel(Elastic, ElasticPP, ElasticPP): max |df| = {diff:.3e} N "
          f"on the fixture history, {worst:.3e} N on 200 random histories")
    if diff > 1e-6 or worst > 1e-6:
        sys.exit("MultiLinear is not the Iwan/Masing construction on these histories")
    write("opensees_trilinear.csv", "u_m,f_multilinear_N,k_multilinear_N_per_m,f_parallel_N",
          np.column_stack([path, ml[:, 0], ml[:, 1], par[:, 0]]))

    # (b)
    t, ag = synthetic_motion(rng)
    write("emulated_motion.csv", "t_s,ground_acc_m_per_s2", np.column_stack([t, ag]))
    res = emulated_opensees(ag, DT)
    write("emulated_opensees.csv", "t_s,x0_m,x1_m,v0_m_per_s,v1_m_per_s,drift_m", res)
    print(f"emulated: peak x0 {np.max(np.abs(res[:, 1])) * 1e3:.3f} mm, "
          f"peak drift {np.max(np.abs(res[:, 5])) * 1e3:.3f} mm")

    # (c)
    ag10 = ag[::10]
    lin = emulated_opensees(ag10, 10 * DT, linear_storey=True,
                            integrator=("KRAlphaExplicit", 0.5), every=5)
    write("emulated_linear_kralpha.csv", "t_s,x0_m,x1_m", lin[:, :3])

    if args.kobe:
        kobe_comparison()


if __name__ == "__main__":
    main()
