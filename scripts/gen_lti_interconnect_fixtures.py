#!/usr/bin/env python3
"""Generate crates/lti/tests/fixtures/interconnect.json: python-control's series, parallel and
feedback connections of state-space models, for `dss_lti::Ss::{series, parallel, feedback}`.

How to run (from the repository root; deterministic, a second):

    python3 scripts/gen_lti_interconnect_fixtures.py

Needs numpy and python-control (scripts/requirements.txt). The Rust test
(crates/lti/tests/interconnect.rs) reads the JSON and never needs Python.

For each case the matrices (A, B, C, D) of both operands and of the result are stored (python-
control orders the states of the first operand first, as dss-lti does), with the result's
frequency response at a few points s = j*w as [re, im] pairs (row-major p x m per point).
"""

import json
import os

import control
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "lti", "tests",
                   "fixtures", "interconnect.json")


def ss(a, b, c, d):
    return control.ss(np.array(a, float), np.array(b, float), np.array(c, float), np.array(d, float))


def mats(s):
    """The four matrices as flat row-major lists with their shapes (n states, m inputs, p outputs)."""
    n, m, p = s.nstates, s.ninputs, s.noutputs
    out = {"n": n, "m": m, "p": p}
    for k, shape in (("A", (n, n)), ("B", (n, m)), ("C", (p, n)), ("D", (p, m))):
        out[k] = [float(v) for v in np.asarray(getattr(s, k), float).reshape(shape).flatten()]
    return out


def freq(s, ws):
    out = []
    for w in ws:
        h = np.atleast_2d(s(1j * w))
        out.append([[float(v.real), float(v.imag)] for v in h.flatten()])
    return out


def main():
    # A 2-input, 2-output third-order system with feed-through, a 2x2 first-order compensator,
    # SISO servo-like plants (the rig's shapes), and a static gain.
    g = ss([[-1.0, 2.0, 0.0], [-3.0, -0.5, 1.0], [0.0, 0.2, -40.0]],
           [[1.0, 0.0], [0.0, 2.0], [0.5, -1.0]],
           [[1.0, 0.0, 3.0], [0.0, -1.0, 0.5]],
           [[0.1, 0.0], [0.0, 0.2]])
    k = ss([[-5.0]], [[1.0, 0.5]], [[2.0], [-1.0]], [[0.3, 0.0], [0.1, 0.4]])
    valve = control.tf2ss(control.tf([2.0e5 * 1.0], [1.0, 600.0, 2.0e5]))
    act = control.tf2ss(control.tf([1.0], [1.0, 3.0]))
    csi = control.tf2ss(control.tf([5.0, 1.0], [0.01, 1.0]))
    gain = ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.5]])
    ws = [0.1, 1.0, 10.0, 100.0, 1000.0]
    cases = []

    def add(name, op, s1, s2, r, sign=None):
        c = {"name": name, "op": op, "sys1": mats(s1), "sys2": mats(s2), "result": mats(r),
             "w": ws, "freq": freq(r, ws)}
        if sign is not None:
            c["sign"] = sign
        cases.append(c)

    add("mimo series", "series", g, k, control.series(g, k))
    add("mimo parallel", "parallel", g, k, control.parallel(g, k))
    add("mimo negative feedback", "feedback", g, k, control.feedback(g, k, sign=-1), -1.0)
    add("mimo positive feedback", "feedback", g, k, control.feedback(g, k, sign=1), 1.0)
    add("valve then actuator", "series", valve, act, control.series(valve, act))
    add("actuator with lead feedback", "feedback", act, csi, control.feedback(act, csi, sign=-1), -1.0)
    add("gain then valve", "series", gain, valve, control.series(gain, valve))
    add("valve parallel gain", "parallel", valve, gain, control.parallel(valve, gain))
    add("unity feedback of a biproper lead", "feedback", csi,
        ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]]),
        control.feedback(csi, 1, sign=-1), -1.0)
    with open(OUT, "w") as f:
        json.dump({"description": "python-control %s series/parallel/feedback" % control.__version__,
                   "cases": cases}, f, separators=(",", ":"))
    print("wrote", OUT)


if __name__ == "__main__":
    main()
