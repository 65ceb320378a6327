#!/usr/bin/env python3
"""A genericClient element with more than one degree of freedom at the site, against
`dss rig serve --protocol openfresco` (which serves one actuator and refuses it).

    python3 scripts/openfresco_multidof.py OUT.json --port 8090 [--dofs 2] [--udp]

A 2-D model (2 DOFs a node); node 2, free with a mass, carries the element with `-dof 1 2` (or
`-dof 1 2 3` in a 3-DOF frame model for --dofs 3): the element then sends the site the sizes of
a trial vector of length n. A few steps of a transient analysis are attempted; OUT.json says how
far OpenSees got ({"status": "ok"|"failed", "steps": k, "dofs": n}: a step fails when the
analysis does or its displacement is NaN).
"""
import argparse
import json
import math

import openseespy.opensees as ops


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--dofs", type=int, default=2, choices=[2, 3])
    p.add_argument("--udp", action="store_true")
    a = p.parse_args()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", a.dofs)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 0.0)
    ops.fix(1, *([1] * a.dofs))
    ops.mass(2, *([1000.0] * a.dofs))
    dofs = list(range(1, a.dofs + 1))
    ops.element("genericClient", 1, "-node", 2, "-dof", *dofs, "-server", a.port, "127.0.0.1",
                *(["-udp"] if a.udp else []))
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, *([1.0] * a.dofs))
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("FixedNumIter", 1)
    ops.algorithm("Linear")
    ops.integrator("CentralDifference")
    ops.analysis("Transient")
    steps, status = 0, "ok"
    for _ in range(5):
        # A site that refuses answers NaN forces: the step fails, or its displacement is NaN.
        if ops.analyze(1, 0.01) != 0 or math.isnan(ops.nodeDisp(2, 1)):
            status = "failed"
            break
        steps += 1
    with open(a.out, "w") as f:
        json.dump({"status": status, "steps": steps, "dofs": a.dofs}, f)


if __name__ == "__main__":
    main()
