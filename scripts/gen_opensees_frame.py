#!/usr/bin/env python3
"""An OpenSees 2-D frame for dss' matrix-form numerical substructures (crates/structure/tests/
fixtures/opensees_frame/): its exported mass, damping and stiffness matrices and OpenSees' own
transient response, which dss reproduces from the matrices (crates/structure/tests/opensees_frame.rs).

Deterministic (no randomness): running it twice gives identical files. Needs openseespy (3.7
used), numpy and scipy; openseespy needs Debian's libblas3 and liblapack3
(`apt-get install -y libblas3 liblapack3`).

    python3 scripts/gen_opensees_frame.py

The frame: 3 bays of 6 m, 4 storeys of 3.5 m, elasticBeamColumn columns and beams (Linear
transformation, no gravity, no P-Delta). Nonlinear zero-length springs:
* under each column, between a fixed ground node and the column's base node: horizontal (dir 1)
  a MultiLinear trilinear law (the paper's kinematic/Masing trilinear, identical to dss'
  `trilinear`, see docs/validation.md), vertical and rotational elastic;
* at the left end of each beam of bay 0 (a plastic hinge), between the column node and a
  coincident beam-end node: rotational (dir 3) a MultiLinear trilinear in moment-rotation,
  horizontal and vertical stiff elastic.
Lumped masses in all three DOFs of every free node (so that M is positive definite, as the
explicit schemes need); Rayleigh damping alphaM M + betaKinit K_init of the beam-columns
(zeroLength with -doRayleigh 0). Ground motion: UniformExcitation in dir 1 of a deterministic
synthetic record (sum of decaying sines, 8 s at 2 ms); Newmark 0.5 0.25, Newton, NormDispIncr
1e-12.

The export recipe (also in docs/configuration.md): system FullGeneral, numberer Plain,
constraints Plain, integrator GimmeMCK (m, c, k) and printA('-ret') after analyze(1, 0.0) give
M (1, 0, 0), C (0, 1, 0) and K (0, 0, 1) in equation order; nodeDOFs(tag) maps nodes to
equations. The springs' nonlinear directions are removed from K (their initial stiffness,
k0 e e^T) and given to dss as elements instead.

Files: M.mtx, C.mtx, K.mtx (Matrix Market coordinate, scipy.io.mmwrite, 17 digits),
frame.npz (M, C, K dense, numpy), frame.mat (M, C, K, MATLAB level 5, scipy.io.savemat),
frame.toml (the dss [numerical] description: the matrix files, the influence vector, the
elements), motion.csv (the ground acceleration per step), response.csv (OpenSees' displacements
of selected DOFs every 8th step, with their equation numbers in the header).
"""

import os

import numpy as np
import openseespy.opensees as ops
import scipy.io
import scipy.sparse

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "crates", "structure", "tests", "fixtures", "opensees_frame")

BAYS, STOREYS = 3, 4
L, H = 6.0, 3.5  # m
E = 200e9  # Pa
A_COL, I_COL = 1.0e-2, 2.0e-4  # m^2, m^4
A_BEAM, I_BEAM = 8.0e-3, 3.0e-4
M_FLOOR_NODE, I_NODE = 5000.0, 50.0  # kg, kg m^2
M_BASE_NODE, I_BASE = 500.0, 5.0
M_HINGE, I_HINGE = 100.0, 5.0
K_STIFF = 1e10  # N/m of the hinges' translational springs
K_VERT, K_ROT = 5e9, 5e8  # base springs' vertical (N/m) and rotational (N m/rad) stiffness
BASE_LAW = dict(k0=2.0e7, d1=0.004, d2=0.012, k2_ratio=0.5, k3_ratio=0.1)  # N/m, m
HINGE_LAW = dict(k0=6.0e7, d1=0.0015, d2=0.005, k2_ratio=0.5, k3_ratio=0.1)  # N m/rad, rad
ALPHA_M, BETA_KINIT = 0.25, 0.002
DT, DURATION, EVERY = 0.002, 8.0, 8


def node(s, c):
    return 100 * s + c + 1


def multilinear(tag, law):
    k0, d1, d2 = law["k0"], law["d1"], law["d2"]
    f1 = k0 * d1
    f2 = f1 + law["k2_ratio"] * k0 * (d2 - d1)
    d3 = 1.0  # far beyond any deformation used: MultiLinear is perfectly plastic past its last point
    f3 = f2 + law["k3_ratio"] * k0 * (d3 - d2)
    ops.uniaxialMaterial("MultiLinear", tag, d1, f1, d2, f2, d3, f3)


def motion():
    t = np.arange(int(round(DURATION / DT)) + 1) * DT
    env = np.minimum(t / 1.0, 1.0) * np.exp(-0.25 * np.maximum(t - 3.0, 0.0))
    acc = env * (4.0 * np.sin(2 * np.pi * 1.1 * t) + 2.5 * np.sin(2 * np.pi * 2.7 * t + 0.4)
                 + 1.5 * np.sin(2 * np.pi * 5.3 * t + 1.1))
    acc[0] = 0.0
    return acc


def build():
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.geomTransf("Linear", 1)
    multilinear(1, BASE_LAW)
    multilinear(2, HINGE_LAW)
    ops.uniaxialMaterial("Elastic", 3, K_VERT)
    ops.uniaxialMaterial("Elastic", 4, K_ROT)
    ops.uniaxialMaterial("Elastic", 5, K_STIFF)
    springs = []  # (kind, node1, node2)
    ele = 1
    for c in range(BAYS + 1):
        g = 1000 + c
        ops.node(g, c * L, 0.0)
        ops.fix(g, 1, 1, 1)
        ops.node(node(0, c), c * L, 0.0)
        ops.mass(node(0, c), M_BASE_NODE, M_BASE_NODE, I_BASE)
        ops.element("zeroLength", ele, g, node(0, c), "-mat", 1, 3, 4, "-dir", 1, 2, 3,
                    "-doRayleigh", 0)
        springs.append(("base", g, node(0, c)))
        ele += 1
    for s in range(1, STOREYS + 1):
        for c in range(BAYS + 1):
            ops.node(node(s, c), c * L, s * H)
            ops.mass(node(s, c), M_FLOOR_NODE, M_FLOOR_NODE, I_NODE)
        h = 500 + s
        ops.node(h, 0.0, s * H)
        ops.mass(h, M_HINGE, M_HINGE, I_HINGE)
        ops.element("zeroLength", ele, node(s, 0), h, "-mat", 5, 5, 2, "-dir", 1, 2, 3,
                    "-doRayleigh", 0)
        springs.append(("hinge", node(s, 0), h))
        ele += 1
    for s in range(1, STOREYS + 1):
        for c in range(BAYS + 1):
            ops.element("elasticBeamColumn", ele, node(s - 1, c), node(s, c), A_COL, E, I_COL, 1)
            ele += 1
        for c in range(BAYS):
            left = 500 + s if c == 0 else node(s, c)
            ops.element("elasticBeamColumn", ele, left, node(s, c + 1), A_BEAM, E, I_BEAM, 1)
            ele += 1
    ops.rayleigh(ALPHA_M, 0.0, BETA_KINIT, 0.0)
    return springs


def export():
    ops.wipeAnalysis()
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.analysis("Transient")
    out = {}
    for name, f in (("M", (1.0, 0.0, 0.0)), ("C", (0.0, 1.0, 0.0)), ("K", (0.0, 0.0, 1.0))):
        ops.integrator("GimmeMCK", *f)
        ops.analyze(1, 0.0)
        n = ops.systemSize()
        out[name] = np.array(ops.printA("-ret")).reshape(n, n)
    eq = {tag: ops.nodeDOFs(tag) for tag in ops.getNodeTags()}
    ops.wipeAnalysis()
    return out, eq


def main():
    os.makedirs(OUT, exist_ok=True)
    springs = build()
    mats, eq = export()
    n = mats["M"].shape[0]
    # Nonlinear directions of the springs: dss elements, removed from K.
    k = mats["K"].copy()
    elements = []
    for kind, n1, n2 in springs:
        if kind == "base":
            i = eq[n2][0]
            k[i, i] -= BASE_LAW["k0"]
            elements.append(([i], BASE_LAW))
        else:
            a, b = eq[n2][2], eq[n1][2]  # deformation = theta(node2) - theta(node1)
            kk = HINGE_LAW["k0"]
            k[a, a] -= kk
            k[b, b] -= kk
            k[a, b] += kk
            k[b, a] += kk
            elements.append(([a, b], HINGE_LAW))
    mats["K"] = k
    for name, a in mats.items():
        a = 0.5 * (a + a.T)
        a[np.abs(a) < 1e-9 * np.abs(a).max()] = 0.0
        mats[name] = a
        scipy.io.mmwrite(os.path.join(OUT, f"{name}.mtx"), scipy.sparse.coo_matrix(a),
                         precision=17, comment=f"OpenSees frame: {name} (scripts/gen_opensees_frame.py)")
    np.savez_compressed(os.path.join(OUT, "frame.npz"), **mats)
    scipy.io.savemat(os.path.join(OUT, "frame.mat"), mats, format="5", do_compression=True)
    iota = np.zeros(n)
    for tag, dofs in eq.items():
        if dofs[0] >= 0:
            iota[dofs[0]] = 1.0
    roof = eq[node(STOREYS, 0)][0]
    with open(os.path.join(OUT, "frame.toml"), "w") as f:
        f.write("# Generated by scripts/gen_opensees_frame.py: the OpenSees frame as a dss [numerical].\n")
        f.write('mass = { file = "M.mtx" }\nstiffness = { file = "K.mtx" }\ndamping = { file = "C.mtx" }\n')
        f.write("influence = [" + ", ".join(f"{v:.1f}" for v in iota) + "]\n")
        f.write(f"interface_dof = {eq[node(1, 0)][0]}\n")
        for dofs, law in elements:
            f.write("\n[[elements]]\n")
            f.write(f"dofs = {dofs}\n")
            f.write('hysteresis = { model = "trilinear", ' + ", ".join(
                f"{key} = {law[key]!r}" for key in ("k0", "d1", "d2", "k2_ratio", "k3_ratio")) + " }\n")
    # Transient.
    acc = motion()
    ops.timeSeries("Path", 1, "-dt", DT, "-values", *acc.tolist())
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-12, 50)
    ops.algorithm("Newton")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    picks = [("x_base0", node(0, 0), 0)] + [(f"x_floor{s}", node(s, 0), 0) for s in range(1, STOREYS + 1)]
    picks += [("x_roof3", node(STOREYS, BAYS), 0), ("y_roof3", node(STOREYS, BAYS), 1),
              ("r_col1", node(1, 0), 2), ("r_hinge1", 501, 2), ("r_hinge4", 500 + STOREYS, 2)]
    rows = []
    steps = len(acc) - 1
    for k in range(steps + 1):
        if k > 0 and ops.analyze(1, DT) != 0:
            raise SystemExit(f"OpenSees failed at step {k}")
        if k % EVERY == 0:
            rows.append([k * DT] + [ops.nodeDisp(tag, d + 1) for _, tag, d in picks])
    with open(os.path.join(OUT, "motion.csv"), "w") as f:
        f.write("acc_m_s2\n")
        for a in acc:
            f.write(f"{float(a)!r}\n")
    with open(os.path.join(OUT, "response.csv"), "w") as f:
        f.write("t_s," + ",".join(f"{name}@{eq[tag][d]}" for name, tag, d in picks) + "\n")
        for r in rows:
            f.write(",".join(repr(float(v)) for v in r) + "\n")
    peak = np.max(np.abs(np.array(rows)[:, 1:]), axis=0)
    print(f"{n} equations, {len(elements)} nonlinear springs; roof DOF {roof}; peaks {peak}")
    base_peak = max(abs(r[1]) for r in rows)
    print(f"base spring peak {base_peak:.4f} m (yield at {BASE_LAW['d1']} m)")


if __name__ == "__main__":
    main()
