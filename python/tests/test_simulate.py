"""dss.simulate and ground motions: outputs equal to the CLI's files, no copies, the GIL released
while a test runs, Ctrl-C, UnstableTestError."""

import math
import os
import signal
import threading
import time

import numpy as np
import pandas as pd
import pytest

import dss
from conftest import EXAMPLE, read_csv_exact, read_json

SHORT = {"duration": 10.0}

# Keys of summary.json that measure the machine, not the test.
TIMING = {"wall_time_s", "real_time_factor"}


def test_simulate_equals_the_cli_files(cli, tmp_path):
    cli("simulate", EXAMPLE, "--set", "duration=10", "--no-plots", "-q", "--out", tmp_path)
    ts, summary = dss.simulate(EXAMPLE, overrides=SHORT)
    csv = read_csv_exact(tmp_path / "timeseries.csv")
    assert list(ts.columns) == list(csv.columns)
    pd.testing.assert_frame_equal(ts, csv, check_dtype=False, check_exact=True)
    cli_summary = read_json(tmp_path / "summary.json")
    for k in TIMING:
        summary.pop(k), cli_summary.pop(k)
    assert summary == cli_summary


def test_numpy_arrays_without_pandas_and_without_copies():
    sim = dss.simulate(EXAMPLE, overrides=SHORT, frame=False)
    assert isinstance(sim.timeseries, dict)
    x = sim.timeseries["x_n_m"]
    assert isinstance(x, np.ndarray) and x.dtype == np.float64 and len(x) == 10001
    # The arrays own the engine's buffers (no copy was made to hand them over) …
    assert not x.flags.owndata and x.base is not None
    # … and the DataFrame is made over them without copying.
    df = dss._api._frame(list(sim.timeseries), list(sim.timeseries.values()), None)
    assert np.shares_memory(df["x_n_m"].to_numpy(), x)
    assert sim.completed and sim.outcome["kind"] == "completed"
    assert sim.summary["max_abs_error_m"] == pytest.approx(np.max(np.abs(sim.timeseries["e_m"])), rel=0, abs=0)


def test_motion_from_arrays_equals_the_descriptions_motion():
    m = dss.Motion.builtin()
    assert len(m) == len(m.acc) and m.dt > 0 and m.pga == pytest.approx(np.max(np.abs(m.acc)))
    own = dss.simulate(EXAMPLE, overrides=SHORT, linear=False)
    given = dss.simulate(EXAMPLE, (m.acc, m.dt), overrides=SHORT, linear=False)
    pd.testing.assert_frame_equal(own.timeseries, given.timeseries, check_exact=True)
    # In g: the same motion.
    g = dss.motion(m.acc / 9.80665, m.dt, units="g")
    np.testing.assert_allclose(g.acc, m.acc, rtol=1e-15)
    twice = m.scaled(2.0)
    assert twice.pga == 2 * m.pga
    assert dss.simulate(EXAMPLE, twice, overrides=SHORT, linear=False).summary["peak_x_n_m"] > own.summary["peak_x_n_m"]


def test_motion_from_a_file_as_the_cli_reads_it(cli, shared, tmp_path):
    kobe = shared / "ground-motions" / "kobe.txt"
    if not kobe.exists():
        pytest.skip(f"{kobe} is absent")
    args = ["--ground-motion", kobe, "--scale", "0.3", "--set", "duration=8"]
    cli("simulate", EXAMPLE, *args, "--no-plots", "-q", "--out", tmp_path)
    m = dss.load_motion(kobe, scale=0.3)
    ts, summary = dss.simulate(EXAMPLE, m, overrides={"duration": 8.0})
    pd.testing.assert_frame_equal(ts, read_csv_exact(tmp_path / "timeseries.csv"), check_dtype=False, check_exact=True)


def test_bad_records_are_record_errors(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("# units = g\n0.1\n0.2\nabc\n")
    with pytest.raises(dss.RecordError) as e:
        dss.load_motion(p, dt=0.01)
    assert str(p) in str(e.value)
    with pytest.raises(dss.RecordError):
        dss.motion([0.0, math.nan, 1.0], 0.01)
    with pytest.raises(dss.RecordError):
        dss.motion([0.0, 1.0], -0.01)


def test_check_raises_unstable_test_error_with_the_outcome():
    over = {"rig.limits.stroke": 0.02, "duration": 15.0}
    sim = dss.simulate(EXAMPLE, overrides=over)
    assert sim.outcome["kind"] == "rig-limit" and not sim.completed
    with pytest.raises(dss.UnstableTestError) as e:
        dss.simulate(EXAMPLE, overrides=over, check=True)
    assert e.value.outcome["kind"] == "rig-limit" and e.value.summary["outcome"]["cause"] == "stroke"
    assert isinstance(e.value, dss.Error)


def test_a_second_thread_progresses_while_a_simulation_runs():
    d = dss.load(EXAMPLE, {"duration": 200.0, "reference.enabled": False})
    done = threading.Event()
    result = {}

    def work():
        result["sim"] = dss.simulate(d, linear=False, frame=False)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    t.start()
    time.sleep(0.001)
    while not done.is_set():
        ticks += 1
    t.join()
    assert result["sim"].completed
    # Holding the GIL for the whole test would leave this loop a handful of ticks.
    assert ticks > 10_000, ticks


def test_ctrl_c_stops_a_simulation_with_keyboard_interrupt():
    d = dss.load(EXAMPLE, {"duration": 2000.0, "reference.enabled": False})
    main = threading.get_ident()
    timer = threading.Timer(0.3, lambda: signal.pthread_kill(main, signal.SIGINT))
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        dss.simulate(d, linear=False, frame=False)
    stopped = time.perf_counter() - started
    timer.join()
    # The whole test takes several seconds; it stopped soon after the signal.
    full = dss.simulate(d.with_overrides(["duration=200"]), linear=False, frame=False).summary["wall_time_s"] * 10
    assert stopped < 0.3 + max(0.5, 0.5 * full), (stopped, full)


def _files(d):
    return sorted(p for p in os.listdir(d) if not p.startswith("."))


def test_out_writes_the_cli_folder(cli, tmp_path):
    # The same description through `dss simulate --out` and `dss.simulate(out=...)`: the same
    # files, the same time series byte for byte, the same summary, the same figures.
    a, b = tmp_path / "cli", tmp_path / "py"
    cli("simulate", EXAMPLE, "--set", "duration=4", "--html", "-q", "--out", a)
    sim = dss.simulate(EXAMPLE, overrides={"duration": 4.0}, out=b, html=True, linear=False)
    assert _files(a) == _files(b) == sorted(
        ["timeseries.csv", "summary.json", "time-history.png", "time-history.svg", "hysteresis.png",
         "hysteresis.svg", "report.html"])
    assert sorted(os.path.basename(f) for f in sim.files) == _files(b)
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    for name in ("time-history.svg", "hysteresis.svg"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa, sb = read_json(a / "summary.json"), read_json(b / "summary.json")
    for k in TIMING:
        sa.pop(k), sb.pop(k)
    assert sa == sb
    # With out=, the summary has the linear verdict as the CLI's has (even with linear=False).
    assert "linear" in sim.summary and sim.summary["linear"] == sa["linear"]
    # The returned frame is the folder's time series.
    csv = read_csv_exact(b / "timeseries.csv")
    pd.testing.assert_frame_equal(sim.timeseries, csv, check_dtype=False, check_exact=True)
    # The folder is the CLI's: its manifest says so, and the CLI may run into it again.
    assert read_json(b / ".dss-run.json")["command"] == "simulate"
    cli("simulate", EXAMPLE, "--set", "duration=4", "--no-plots", "-q", "--out", b)
    assert _files(b) == ["summary.json", "timeseries.csv"]


def test_out_npy_and_no_plots_and_a_foreign_folder(tmp_path):
    d = tmp_path / "o"
    sim = dss.simulate(EXAMPLE, overrides={"duration": 2.0}, out=d, plots=False, format="npy")
    assert _files(d) == ["summary.json", "timeseries.npy"]
    arr = np.load(d / "timeseries.npy")
    assert list(arr.dtype.names) == list(sim.timeseries.columns)
    np.testing.assert_array_equal(arr["x_n_m"], sim.timeseries["x_n_m"].to_numpy())
    with pytest.raises(ValueError, match="csv or npy"):
        dss.simulate(EXAMPLE, overrides={"duration": 2.0}, out=d, format="parquet")
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(dss.Error, match="notes.txt"):
        dss.simulate(EXAMPLE, overrides={"duration": 2.0}, out=foreign, plots=False)
    with pytest.warns(RuntimeWarning, match="notes.txt"):
        dss.simulate(EXAMPLE, overrides={"duration": 2.0}, out=foreign, plots=False, force=True)
    assert (foreign / "notes.txt").read_text() == "mine" and (foreign / "timeseries.csv").exists()
