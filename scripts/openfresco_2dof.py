#!/usr/bin/env python3
"""The paper's 2-DOF base-isolated structure in OpenSees (openseespy), monolithic or with the
bearing as a genericClient element served by `dss rig serve --protocol openfresco`.

    python3 scripts/openfresco_2dof.py monolithic OUT.json
    python3 scripts/openfresco_2dof.py hybrid OUT.json --port 8090 [--host 127.0.0.1] [--explicit] [--duration 10] [--udp]

Values of examples/openfresco.toml (Enokida, Stoten & Kajiwara 2016, section 2.2): m_0n = 9885 kg,
m_1n = 10000 kg, bearing m_p = 114.3 kg, c_p = 354.6 N s/m, k_p = 158.4 kN/m; first storey
c_1n = 354.6 N s/m, trilinear (k0 = 158.4 kN/m, halving at 15 mm, a tenth at 30 mm). Ground
motion: a 0.45 Hz sine under a sin^2 envelope (8 s, 0.5 m/s^2 peak), dt of the analysis.

In the hybrid model node 2 carries m_0n only; the bearing's inertia m_p*a and its damping come
back in the measured force, and the bearing's share of the earthquake load, -m_p*ag, is applied
at node 2 by a load pattern (as a substructured test applies it: the paper's eq. 13).
Writes the displacements of nodes 2 and 3 and the bearing's force per step as JSON, and the wall
time of the analysis loop (`wall_s`: with the site, its round trips).
"""
import argparse
import json
import math
import sys
import time

import openseespy.opensees as ops

M0N, M1N = 9885.0, 10000.0
MP, CP, KP = 114.3, 354.6, 158.4e3
C1, K0, D1, D2 = 354.6, 158.4e3, 0.015, 0.030


def ground(t, amp=0.5, f=0.45, td=8.0):
    if t >= td:
        return 0.0
    return amp * math.sin(2 * math.pi * f * t) * math.sin(math.pi * t / td) ** 2


def build(hybrid, port, dt, n, udp=False, host="127.0.0.1"):
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(1, 0.0)
    ops.node(2, 0.0)
    ops.node(3, 0.0)
    ops.fix(1, 1)
    ops.mass(2, M0N if hybrid else M0N + MP)
    ops.mass(3, M1N)
    # first storey: trilinear (Hysteretic, no pinching or damage) with a dashpot
    s1 = K0 * D1
    s2 = s1 + 0.5 * K0 * (D2 - D1)
    s3 = s2 + 0.1 * K0 * (1.0 - D2)
    ops.uniaxialMaterial("Hysteretic", 1, s1, D1, s2, D2, s3, 1.0, -s1, -D1, -s2, -D2, -s3, -1.0, 1.0, 1.0, 0.0, 0.0)
    ops.uniaxialMaterial("Viscous", 2, C1, 1.0)
    ops.uniaxialMaterial("Parallel", 3, 1, 2)
    ops.element("zeroLength", 2, 2, 3, "-mat", 3, "-dir", 1)
    if hybrid:
        # -udp: OpenSees's UDP_Socket instead of TCP_Socket (dss rig serve --transport udp)
        ops.element("genericClient", 1, "-node", 2, "-dof", 1, "-server", port, host,
                    *(["-udp"] if udp else []))
    else:
        ops.uniaxialMaterial("Elastic", 4, KP)
        ops.uniaxialMaterial("Viscous", 5, CP, 1.0)
        ops.uniaxialMaterial("Parallel", 6, 4, 5)
        ops.element("zeroLength", 1, 1, 2, "-mat", 6, "-dir", 1)
    ag = [ground(k * dt) for k in range(n + 2)]
    ops.timeSeries("Path", 1, "-dt", dt, "-values", *ag)
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    if hybrid:
        # the bearing mass's share of the earthquake load
        ops.timeSeries("Path", 2, "-dt", dt, "-values", *[-MP * a for a in ag])
        ops.pattern("Plain", 2, 2)
        ops.load(2, 1.0)
    return ag


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["monolithic", "hybrid"])
    p.add_argument("out")
    p.add_argument("--port", type=int, default=8090)
    p.add_argument("--host", default="127.0.0.1", help="the site's address")
    p.add_argument("--dt", type=float, default=0.005)
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--explicit", action="store_true",
                   help="explicit Newmark (one trial per step, as a real-time hybrid test)")
    p.add_argument("--udp", action="store_true",
                   help="genericClient over UDP (-udp) instead of TCP")
    a = p.parse_args()
    n = int(round(a.duration / a.dt))
    hybrid = a.mode == "hybrid"
    build(hybrid, a.port, a.dt, n, a.udp, a.host)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    if a.explicit:
        ops.algorithm("Linear")
        ops.integrator("ExplicitDifference")
    else:
        ops.test("NormDispIncr", 1e-13, 100)
        ops.algorithm("Newton")
        ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    t, x2, x3, f = [], [], [], []
    status = "completed"
    t0 = time.perf_counter()
    for k in range(n):
        if ops.analyze(1, a.dt) != 0:
            status = f"analysis failed at step {k + 1}"
            break
        d2, d3 = ops.nodeDisp(2, 1), ops.nodeDisp(3, 1)
        if not (math.isfinite(d2) and math.isfinite(d3)):
            # the experimental site stopped: it answers NaN forces until the element ends
            status = f"the experimental site stopped (non-finite response at step {k + 1})"
            break
        t.append(ops.getTime())
        x2.append(d2)
        x3.append(d3)
        fb = ops.eleResponse(1, "force")[0]
        f.append(fb if math.isfinite(fb) else None)  # JSON has no NaN
    wall = time.perf_counter() - t0
    ops.wipe()  # destroys the genericClient: OpenSees sends DIE
    json.dump({"mode": a.mode, "status": status, "dt_s": a.dt, "t_s": t, "x_0_m": x2,
               "x_1_m": x3, "f_bearing_N": f, "wall_s": wall}, open(a.out, "w"))
    return 0 if status == "completed" else 3


if __name__ == "__main__":
    sys.exit(main())
