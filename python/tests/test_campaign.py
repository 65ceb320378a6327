"""dss.campaign: the cells (shared with dss sweep), determinism, Parquet resume, Dask on a
LocalCluster of 2 worker processes, a killed worker."""

import os
import signal
import time

import numpy as np
import pandas as pd
import pytest

import dss
from conftest import EXAMPLE

# Short tests keep the suite quick: 4 s of the built-in motion.
BASE = {"duration": 4.0}
GRID = dict(
    estimates={"design.physical.stiffness": [0.5, 1.0, 2.0]},
    delays=[0.004, 0.006],
    plants={"rig.specimen.damping": [0.9, 1.1]},
    schemes=["lsc", "nlsc"],
)


def test_cell_seed_is_a_63_bit_splitmix():
    seeds = [dss.cell_seed(7, i) for i in range(1000)]
    assert len(set(seeds)) == 1000 and all(0 <= s < 2**63 for s in seeds)
    assert dss.cell_seed(7, 3) == seeds[3] != dss.cell_seed(8, 3)


def test_a_grid_has_one_row_per_cell_with_inputs_and_criteria():
    r = dss.campaign(EXAMPLE, overrides=BASE, progress=False, **GRID)
    f = r.frame
    assert len(f) == 3 * 2 * 2 * 2 and list(f["index"]) == list(range(24))
    for c in ["record", "scale", "design.physical.stiffness_multiplier", "rig.specimen.damping_multiplier",
              "delay_s", "scheme", "seed", "outcome", "max_abs_error_m", "J1_ms", "J2_percent",
              "J3_percent", "peak_x_n_m", "peak_f_p_N", "peak_drift_0_m", "steps"]:
        assert c in f.columns, c
    assert set(f["outcome"]) <= {"completed", "diverged", "tracking-lost", "rig-limit"}
    assert r.summary["cells"] == 24 and r.summary["ran"] == 24 and sum(r.summary["outcomes"].values()) == 24


def test_a_cell_is_the_sweep_cell_and_the_simulation():
    # The description's own cell, three ways: the campaign's cell, dss sweep's cell, dss.simulate.
    over = dict(BASE, **{"rig.seed": dss.cell_seed(0, 0)})
    r = dss.campaign(EXAMPLE, overrides=BASE, schemes=["lsc"], progress=False, j1=True)
    row = r.frame.iloc[0]
    sim = dss.simulate(EXAMPLE, overrides=dict(over, **{"controller.scheme": "lsc", "reference.enabled": False}), linear=False)
    s = sim.summary
    for k in ["max_abs_error_m", "J1_ms", "J2_percent", "J3_percent", "peak_x_n_m", "peak_x_p_m", "peak_f_p_N", "peak_u_m"]:
        assert row[k] == s[k], k
    sw = dss.sweep(EXAMPLE, over, params=["controller.beta"], range=(1.0, 1.0), n=1, schemes=["lsc"], linear=False)
    assert sw.cells["max_abs_error_m"][0] == row["max_abs_error_m"]


def test_local_runs_are_bit_identical_whatever_the_workers_and_batches():
    a = dss.campaign(EXAMPLE, overrides=BASE, progress=False, workers=1, batch=24, **GRID).frame
    b = dss.campaign(EXAMPLE, overrides=BASE, progress=False, workers=2, batch=1, **GRID).frame
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    c = dss.campaign(EXAMPLE, overrides=BASE, progress=False, seed=1, **GRID).frame
    assert not np.array_equal(a["seed"], c["seed"])


def test_a_random_sample_is_deterministic():
    kw = dict(estimates={"design.physical.stiffness": (0.1, 10.0)}, delays=(0.002, 0.008), scales=(0.5, 1.5),
              sample=12, seed=5, overrides=BASE, progress=False)
    a = dss.campaign(EXAMPLE, **kw).frame
    b = dss.campaign(EXAMPLE, workers=1, **kw).frame
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    m = a["design.physical.stiffness_multiplier"]
    assert ((m >= 0.1) & (m <= 10.0)).all() and m.nunique() == 12
    with pytest.raises(ValueError, match="needs sample"):
        dss.campaign(EXAMPLE, delays=(0.002, 0.008), overrides=BASE, progress=False)


def test_records_and_scales():
    m = dss.Motion.builtin()
    # The description's motion, the same as a Motion, and as arrays: the same cell 0.
    rows = [dss.campaign(EXAMPLE, records=[r], overrides=BASE, progress=False).frame.iloc[0]
            for r in (None, m, (m.acc, m.dt))]
    assert rows[0]["record"] == "description" and rows[1]["record"] == m.name
    assert rows[0]["max_abs_error_m"] == rows[1]["max_abs_error_m"] == rows[2]["max_abs_error_m"]
    f = dss.campaign(EXAMPLE, records=[None, m], scales=[1.0, 2.0], overrides=BASE, progress=False).frame
    assert len(f) == 4 and list(f["record_index"]) == [0, 0, 1, 1] and list(f["scale"]) == [1.0, 2.0, 1.0, 2.0]
    assert (f["peak_x_n_m"][1::2].to_numpy() > 1.5 * f["peak_x_n_m"][0::2].to_numpy()).all()


def test_bad_keys_are_refused_before_any_cell_runs():
    with pytest.raises(ValueError, match="not a number"):
        dss.campaign(EXAMPLE, estimates={"design.no_such": [1.0]}, progress=False)
    with pytest.raises(dss.DescriptionError):
        dss.campaign(EXAMPLE, schemes=["xyz"], progress=False)


def test_parquet_parts_resume_where_the_campaign_stopped(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "c"
    full = dss.campaign(EXAMPLE, overrides=BASE, parquet=out, batch=4, progress=False, **GRID)
    parts = sorted(p for p in os.listdir(out) if p.endswith(".parquet"))
    assert len(parts) == 6
    # An interruption: the last three batches never finished.
    for p in parts[3:]:
        os.remove(out / p)
    again = dss.campaign(EXAMPLE, overrides=BASE, parquet=out, batch=4, progress=False, **GRID)
    assert again.summary["resumed"] == 12 and again.summary["ran"] == 12
    pd.testing.assert_frame_equal(full.frame, again.frame, check_exact=True)
    # Another campaign into the same folder is refused.
    with pytest.raises(ValueError, match="another campaign"):
        dss.campaign(EXAMPLE, overrides=BASE, parquet=out, progress=False, seed=9, **GRID)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c:
        with distributed.Client(c) as client:
            yield client


def test_dask_rows_equal_the_local_rows(cluster):
    local = dss.campaign(EXAMPLE, overrides=BASE, progress=False, **GRID).frame
    remote = dss.campaign(EXAMPLE, overrides=BASE, client=cluster, progress=False, **GRID)
    assert remote.summary["where"] == "dask" and remote.summary["workers"] == 2
    pd.testing.assert_frame_equal(local, remote.frame, check_exact=True)


def test_a_killed_worker_loses_nothing_and_no_cell_appears_twice(cluster, tmp_path):
    pytest.importorskip("pyarrow")
    import threading

    kw = dict(overrides={"duration": 40.0}, estimates={"design.physical.stiffness": list(np.linspace(0.5, 2, 20))},
              delays=[0.004, 0.006, 0.008], schemes=["lsc", "nlsc"], batch=2, progress=False)
    before = set(cluster.scheduler_info()["workers"])
    pids = cluster.run(os.getpid)
    victim = sorted(pids.values())[0]
    out = tmp_path / "k"
    killed = {}

    def first_part_written():
        return out.exists() and any(p.endswith(".parquet") for p in os.listdir(out))

    # Kill one worker process (SIGKILL) as soon as the campaign's first rows are written.
    def killer():
        deadline = time.time() + 60
        while not first_part_written() and time.time() < deadline:
            time.sleep(0.005)
        os.kill(victim, signal.SIGKILL)
        killed["at"] = time.time()

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    r = dss.campaign(EXAMPLE, client=cluster, parquet=out, **kw)
    finished = time.time()
    t.join(timeout=5)
    assert killed["at"] < finished, "the campaign ended before the worker was killed"
    f = r.frame
    assert len(f) == 120 and f["index"].is_unique and list(f["index"]) == list(range(120))
    local = dss.campaign(EXAMPLE, **kw).frame
    pd.testing.assert_frame_equal(local, f, check_exact=True)
    parts = pd.concat([pd.read_parquet(out / p) for p in os.listdir(out) if p.endswith(".parquet")])
    assert len(parts) == 120 and parts["index"].is_unique
    # The nanny replaced the killed worker.
    deadline = time.time() + 30
    while set(cluster.scheduler_info()["workers"]) == before and time.time() < deadline:
        time.sleep(0.1)
    assert set(cluster.scheduler_info()["workers"]) != before
