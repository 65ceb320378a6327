#!/usr/bin/env python3
"""Fixtures for the RTHS benchmark (Silva et al. 2020) port.

1. ``crates/rig/tests/fixtures/silva2020.json``: the benchmark's plant
   G_plant = gain·feedback(G_s·feedback(G_a·G_e, G_csi), 1) built with python-control from its
   blocks, for the nominal values and one perturbed set: the frequency response (0.1–500 Hz), the
   expanded denominator, and the zero-order-hold step response at 4096 Hz (scipy cont2discrete).
2. ``crates/analysis/tests/fixtures/rths_reference.json``: the reference structure of
   partitioning case 1 (M, C, K read from $DSS_SHARED_DIR/rths-benchmark/case-1.toml, not
   copied) under a 5 s chirp 0 → 10 Hz of 0.4 m/s² ground acceleration, held over each sample
   (4096 Hz), solved by scipy's exact zero-order-hold discretisation and dlsim; every 32nd
   sample of the three floor displacements.

Run:  DSS_SHARED_DIR=/work/shared python3 scripts/rths_benchmark_fixtures.py
(python3 -m pip install -r scripts/requirements.txt)
"""

import json
import os
import pathlib
import tomllib

import control
import numpy as np
from scipy import signal

ROOT = pathlib.Path(__file__).resolve().parent.parent
T = 1.0 / 4096.0

NOMINAL = dict(gain=1.0261, a1_beta0=2.1283e13, a2=4.2297e6, a3=3.3, beta1=425.0, beta2=9.9976e4,
               m_e=29.13, k_e=1190e3, zeta_e=0.0097)
PERTURBED = dict(NOMINAL, a3=4.6, beta1=421.7, beta2=1.032976e5, k_e=1240e3)


def plant(p):
    s = control.tf("s")
    c_e = 2.0 * p["zeta_e"] * np.sqrt(p["k_e"] * p["m_e"])
    ge = control.tf([1.0], [p["m_e"], c_e, p["k_e"]])
    ga = control.tf([1.0], [1.0, p["a3"]])
    gs = control.tf([p["a1_beta0"]], [1.0, p["beta1"], p["beta2"]])
    gcsi = p["a2"] * s
    g0 = control.feedback(ga * ge, gcsi, -1)
    return p["gain"] * control.feedback(gs * g0, 1, -1), c_e


def plant_fixture(p):
    g, c_e = plant(p)
    g = control.minreal(g, verbose=False)
    num = np.atleast_1d(np.squeeze(g.num[0][0]))
    den = np.atleast_1d(np.squeeze(g.den[0][0]))
    freqs = np.logspace(-1, np.log10(500.0), 25)
    h = [complex(g(2j * np.pi * f)) for f in freqs]
    # ZOH step response of u = 1 mm at 4096 Hz (x[k] after k held samples).
    a, b, c, d = control.ssdata(control.ss(g))
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), T, method="zoh")
    n = 600
    _, y, _ = signal.dlsim((ad, bd, cd, dd, T), np.full(n, 1e-3))
    return {
        "params": dict(p, c_e=c_e),
        "num": num.tolist(),
        "den": den.tolist(),
        "frequency_hz": freqs.tolist(),
        "re": [z.real for z in h],
        "im": [z.imag for z in h],
        "step_amplitude_m": 1e-3,
        "step_x_m": np.squeeze(y).tolist(),
    }


def chirp(n, amplitude=0.4, f0=0.0, f1=10.0, duration=5.0):
    t = np.arange(n) * T
    return amplitude * np.sin(2 * np.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / duration))


def reference_fixture(shared):
    case = tomllib.loads((shared / "rths-benchmark" / "case-1.toml").read_text())
    m, c, k = (np.array(case[x], dtype=float) for x in ("M", "C", "K"))
    n = m.shape[0]
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])
    b = np.concatenate([np.zeros(n), -np.ones(n)]).reshape(-1, 1)  # −M⁻¹·M·ι = −ι
    cc = np.hstack([np.eye(n), np.zeros((n, n))])
    dd = np.zeros((n, 1))
    ad, bd, cd, ddd, _ = signal.cont2discrete((a, b, cc, dd), T, method="zoh")
    samples = int(round(5.0 / T))
    ag = chirp(samples)
    _, y, _ = signal.dlsim((ad, bd, cd, ddd, T), ag)
    every = 32
    return {
        "case": 1,
        "sample_time_s": T,
        "input": "chirp: a_g = 0.4·sin(2π·(f0·t + (f1 − f0)·t²/(2·5 s))), f0 = 0, f1 = 10 Hz, "
                 "t = k·T, held over each sample",
        "samples": samples,
        "every": every,
        "x_m": [y[::every, j].tolist() for j in range(n)],
    }


def main():
    out = ROOT / "crates/rig/tests/fixtures/silva2020.json"
    out.write_text(json.dumps({"nominal": plant_fixture(NOMINAL),
                               "perturbed": plant_fixture(PERTURBED)}, indent=1) + "\n")
    print("wrote", out)
    shared = os.environ.get("DSS_SHARED_DIR")
    if shared is None:
        print("DSS_SHARED_DIR not set: reference fixture not written")
        return
    out = ROOT / "crates/analysis/tests/fixtures/rths_reference.json"
    out.write_text(json.dumps(reference_fixture(pathlib.Path(shared)), indent=1) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
