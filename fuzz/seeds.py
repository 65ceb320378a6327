#!/usr/bin/env python3
"""Writes the synthetic seed inputs of the fuzz corpora (run from fuzz/). None is real data:
the description seeds are the project's examples (copied by hand), the rest is made here."""
import json, math, os, struct, zlib

def put(target, name, data):
    os.makedirs(f"corpus/{target}", exist_ok=True)
    with open(f"corpus/{target}/{name}", "wb") as f:
        f.write(data)

# records: first byte picks the options (see dss_motion::fuzzing::records), then the file.
sine = "".join(f"{50*math.sin(0.3*k):.4e}\t{20*math.cos(0.2*k):.4e}\n" for k in range(12))
timed = "".join(f"{0.005*k:.3f},{math.sin(0.3*k):.5f}\n" for k in range(12))
at2 = ("PEER NGA STRONG MOTION DATABASE RECORD\nSYNTHETIC\nACCELERATION TIME HISTORY IN UNITS OF G\n"
       "NPTS=     8, DT=   .0050 SEC\n  .1000000E-01 -.2000000E-01  .3000000E-01  .1500000E-01\n"
       " -.5000000E-02  .2500000E-02  .0000000E+00  .1000000E-01\n")
old = "PEER STRONG MOTION DATABASE RECORD\nSYNTHETIC\nACCELERATION TIME HISTORY IN UNITS OF G\n    5    0.01000    NPTS, DT\n 0.0 0.1 -0.1 0.05\n 0.0\n"
for i, (name, text) in enumerate([
    ("two_columns", "%Synthetic. Acc. in cm/sec^2 and dt=0.01 sec.\n" + sine),
    ("time_column_csv", "time,acc\n" + timed),
    ("time_ms", "t_ms acc_g\n" + "".join(f"{5*k} {0.01*k%3}\n" for k in range(6))),
    ("hash_header", "# dt = 0.02 s\n# units: m/s2\n0.1\n-0.2\n0.3\n0.4\n"),
    ("at2_new", at2), ("at2_old", old),
    ("fortran", "% dt: 5 ms, gal\n1.5D-03\n-2.0D-03\n.0050\n5.\n"),
]):
    put("records", name, bytes([i * 37 % 256]) + text.encode())

# id_csv: the form `dss rig identify-test` writes, and one with units.
rows = "".join(f"{k*0.001:g},{1e-3*math.sin(0.05*k):e},{1e-3*math.sin(0.05*k-0.3):e},{150*math.sin(0.05*k-0.3):e}\n" for k in range(80))
put("id_csv", "si", ("# synthetic\n# sample_time_s = 0.001\n# interpolation = quadratic\nt_s,u_m,x_p_m,f_p_N\n" + rows).encode())
rows = "".join(f"{k:g},{math.sin(0.05*k):e},{math.sin(0.05*k-0.3):e},{0.15*math.sin(0.05*k-0.3):e}\n" for k in range(80))
put("id_csv", "units", ("t_ms,u_mm,x_p (mm),f_p[kN]\n" + rows).encode())

# protocol: the documented datagrams of crates/rt/tests/fixtures/datagrams.json, raw (mode 0)
# and with the framing to be repaired (mode 1).
with open("../crates/rt/tests/fixtures/datagrams.json") as f:
    doc = json.load(f)
for c in doc["cases"]:
    d = bytes.fromhex(c["hex"])
    put("protocol", c["label"].replace(" ", "_")[:40] + "-raw", b"\x00" + d)
    put("protocol", c["label"].replace(" ", "_")[:40] + "-fixed", b"\x01" + d)
