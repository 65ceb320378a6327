#!/usr/bin/env python3
"""Load every CSV (and the .npy) dss writes with pandas and numpy, without options.

Runs `dss simulate` (LSC and NLSC in block form, CSV and npy), `dss sweep` (a 2x2 grid) and
`dss rig identify-test` (10 s) into a temporary folder, then for each CSV:
`pandas.read_csv(path)` with no options must give float (or, for sweep.csv, the documented
text/boolean) columns, no all-NaN column, times equal to k*T, and no comment rows; the .npy must
load with `numpy.load` as a structured array with the CSV's column names and values.

Usage (not needed by the Rust tests; see docs/outputs.md):
    pip install numpy pandas
    python3 scripts/check_outputs_pandas.py [path/to/dss]   # default: target/release/dss
"""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
DSS = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "dss")
CONFIG = str(ROOT / "examples" / "enokida2016.toml")


def run(*args):
    r = subprocess.run([DSS, *args], capture_output=True, text=True)
    if r.returncode not in (0, 3):
        sys.exit(f"dss {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")


def check_numeric(path, ts=None):
    df = pd.read_csv(path)
    assert all(df.dtypes.map(lambda d: d.kind in "fi")), f"{path}: {df.dtypes}"
    for c in df.columns:
        assert df[c].notna().any(), f"{path}: {c} is all NaN"
        assert not str(c).startswith("#"), f"{path}: comment line"
    if ts is not None:
        k = np.arange(len(df))
        assert np.array_equal(df["t_s"].to_numpy(), np.array([float(f"{x * ts:.12g}") for x in k]))
    return df


with tempfile.TemporaryDirectory() as d:
    d = Path(d)
    common = ["--quiet", "--no-plots", "--set", "duration=5"]
    run("simulate", *common, "--scheme", "lsc", "--out", str(d / "lsc"), CONFIG)
    lsc = check_numeric(d / "lsc" / "timeseries.csv", 1e-3)
    assert "sigma_m" not in lsc.columns, "LSC computes no sigma"
    summary = json.loads((d / "lsc" / "summary.json").read_text())
    assert summary["sample_time_s"] == 0.001

    block = ["--set", "controller.nlsc_form=block"]
    run("simulate", *common, *block, "--scheme", "nlsc", "--out", str(d / "nlsc"), CONFIG)
    nlsc = check_numeric(d / "nlsc" / "timeseries.csv", 1e-3)
    assert "sigma_m" in nlsc.columns

    run("simulate", *common, *block, "--scheme", "nlsc", "--format", "npy", "--out",
        str(d / "npy"), CONFIG)
    a = np.load(d / "npy" / "timeseries.npy")
    assert list(a.dtype.names) == list(nlsc.columns), (a.dtype.names, list(nlsc.columns))
    frame = pd.DataFrame(a)
    for c in nlsc.columns:
        if c != "t_s":
            assert np.array_equal(frame[c].to_numpy(), nlsc[c].to_numpy(), equal_nan=True), c
    assert np.allclose(frame["t_s"], nlsc["t_s"], rtol=1e-15, atol=0)

    run("sweep", "--quiet", "--no-plots", "--n", "2", "--out", str(d / "sweep"), CONFIG)
    sweep = pd.read_csv(d / "sweep" / "sweep.csv")
    assert sweep["max_abs_error_m"].dtype.kind == "f"
    assert sweep["virtual_stable"].dtype == bool, sweep["virtual_stable"].dtype
    assert sweep.columns[0] == "scheme"

    run("rig", "identify-test", "--duration", "10", "--out", str(d / "id" / "record.csv"), CONFIG)
    rec = check_numeric(d / "id" / "record.csv", 1e-3)
    assert list(rec.columns) == ["t_s", "u_m", "x_p_m", "f_p_N"]
    meta = json.loads((d / "id" / "record.json").read_text())
    assert meta["sample_time_s"] == 0.001 and meta["interpolation"] == "quadratic"

print(f"pandas {pd.__version__}, numpy {np.__version__}: every CSV and the .npy load without options")
