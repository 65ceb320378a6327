#!/usr/bin/env python3
"""Generate crates/rig/tests/fixtures/linear_rig.json: the RTHS benchmark's plant (Silva et al.
2020) written as a general linear rig model (`[rig] transfer = { model = "linear", ... }`), in
both forms, with its frequency response from python-control.

How to run (from the repository root; deterministic, a second):

    python3 scripts/linear_rig_fixtures.py

Needs numpy and python-control (scripts/requirements.txt). The Rust tests
(crates/rig/tests/linear.rs) read the JSON and never need Python.

The actuator of the linear model maps the command w and the specimen's displacement x_p to the
force F on the specimen. For the benchmark's blocks (servo-valve G_s = a1b0/(s^2 + b1 s + b2) in a
unit displacement loop, actuator 1/(s + a3), CSI a2 s, gain on the command):

    F = [gain a1b0 w - (a1b0 + a2 s D_s) x_p] / ((s + a3) D_s),   D_s = s^2 + b1 s + b2.

Stored: the nominal parameters and specimen, the coefficients (den, num_command,
num_displacement), a state-space form made of python-control realisations of the two transfer
functions side by side (6 states, not minimal), and the frequency response x_p/w of the loop
closed with the specimen P = 1/(m s^2 + c s + k), python-control's
`gw * feedback(P, gx, sign=+1)`, at a few frequencies.
"""

import json
import os

import control
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "rig", "tests",
                   "fixtures", "linear_rig.json")
P = dict(gain=1.0261, a1_beta0=2.1283e13, a2=4.2297e6, a3=3.3, beta1=425.0, beta2=9.9976e4,
         m_e=29.13, k_e=1190e3, zeta_e=0.0097)


def main():
    p = P
    c_e = 2.0 * p["zeta_e"] * np.sqrt(p["k_e"] * p["m_e"])
    ds = np.array([1.0, p["beta1"], p["beta2"]])
    den = np.polymul([1.0, p["a3"]], ds)
    num_w = np.array([p["gain"] * p["a1_beta0"]])
    num_x = -np.polyadd([p["a1_beta0"]], p["a2"] * np.polymul([1.0, 0.0], ds))
    gw = control.tf(num_w, den)
    gx = control.tf(num_x, den)
    spec = control.tf([1.0], [p["m_e"], c_e, p["k_e"]])
    loop = gw * control.feedback(spec, gx, sign=1)
    freqs = [0.1, 1.0, 5.0, 10.0, 20.0, 40.0, 60.0, 100.0, 200.0, 500.0]
    h = [loop(2j * np.pi * f) for f in freqs]
    # Direct check against the benchmark's own block algebra (python-control feedback).
    ge = spec
    ga = control.tf([1.0], [1.0, p["a3"]])
    gcsi = control.tf([p["a2"], 0.0], [1.0])
    gs = control.tf([p["a1_beta0"]], list(ds))
    g0 = control.feedback(ga * ge, gcsi, -1)
    bench = p["gain"] * control.feedback(gs * g0, 1, -1)
    for f, v in zip(freqs, h):
        b = bench(2j * np.pi * f)
        assert abs(v - b) <= 1e-8 * abs(b), (f, v, b)
    sw, sx = control.tf2ss(gw), control.tf2ss(gx)
    n1, n2 = sw.nstates, sx.nstates
    a = np.zeros((n1 + n2, n1 + n2))
    a[:n1, :n1] = sw.A
    a[n1:, n1:] = sx.A
    b = np.zeros((n1 + n2, 2))
    b[:n1, 0] = np.asarray(sw.B).flatten()
    b[n1:, 1] = np.asarray(sx.B).flatten()
    c = np.hstack([np.asarray(sw.C), np.asarray(sx.C)])
    d = np.array([[float(np.asarray(sw.D)[0, 0]), float(np.asarray(sx.D)[0, 0])]])
    out = {
        "description": "RTHS benchmark plant as model = \"linear\"; python-control %s" % control.__version__,
        "params": dict(p, c_e=float(c_e)),
        "den": [float(x) for x in den],
        "num_command": [float(x) for x in num_w],
        "num_displacement": [float(x) for x in num_x],
        "a": a.tolist(), "b": b.tolist(), "c": c.tolist(), "d": d.tolist(),
        "frequency_hz": freqs,
        "re": [float(v.real) for v in h],
        "im": [float(v.imag) for v in h],
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", OUT)


if __name__ == "__main__":
    main()
