"""Fixtures of the Python package's tests: the checkout's examples and the `dss` binary."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "enokida2016.toml"
POOR = ROOT / "examples" / "enokida2016-poor.toml"


def cli_path():
    p = os.environ.get("DSS_CLI")
    if p and Path(p).exists():
        return Path(p)
    for c in (ROOT / "target" / "debug" / "dss", ROOT / "target" / "release" / "dss"):
        if c.exists():
            return c
    found = shutil.which("dss")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def cli():
    """Run the `dss` binary (scripts/test-all points DSS_CLI at the one cargo test built)."""
    exe = cli_path()
    if exe is None:
        pytest.skip("the dss binary is absent (set DSS_CLI, or run scripts/test-all)")

    def run(*args, check=True):
        out = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check and out.returncode not in (0, 3, 4, 5):
            raise AssertionError(f"dss {' '.join(map(str, args))}: {out.returncode}\n{out.stderr}")
        return out

    return run


@pytest.fixture(scope="session")
def example():
    return EXAMPLE


@pytest.fixture(scope="session")
def shared():
    d = os.environ.get("DSS_SHARED_DIR")
    if not d or not Path(d).is_dir():
        pytest.skip("DSS_SHARED_DIR is not set: the shared ground-motion records are absent")
    return Path(d)


def read_json(p):
    with open(p) as f:
        return json.load(f)


def read_csv_exact(p, **kw):
    """A CSV as pandas reads it to the last bit: pandas 3 parses round-trip by default (and
    deprecates asking for it); older pandas needs `float_precision="round_trip"`."""
    import pandas as pd

    if int(pd.__version__.split(".")[0]) < 3:
        kw.setdefault("float_precision", "round_trip")
    return pd.read_csv(p, **kw)
