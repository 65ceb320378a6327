"""dss.benchmark_rths: the RTHS benchmark (Silva et al. 2020) through the library function of
`dss benchmark rths`: the same trials and percentiles as the CLI's files, determinism, errors."""

import math
import os
import signal
import threading
import time

import numpy as np
import pandas as pd
import pytest

import dss
from conftest import read_csv_exact, read_json

# One short campaign: case 1, El Centro, the nominal and one perturbed plant, LSC and NLSC.
KW = dict(cases=[1], inputs=["elcentro"], trials=1, schemes=["lsc", "nlsc"], seed=7)
CLI_ARGS = ["--cases", "1", "--inputs", "elcentro", "--trials", "1", "--schemes", "lsc,nlsc", "--seed", "7"]


@pytest.fixture(scope="module")
def bench():
    d = os.environ.get("DSS_SHARED_DIR")
    if not d or not os.path.isdir(os.path.join(d, "rths-benchmark")):
        pytest.skip("DSS_SHARED_DIR/rths-benchmark is absent: the RTHS benchmark's numbers are needed")
    return d


@pytest.fixture(scope="module")
def run(bench, tmp_path_factory):
    out = tmp_path_factory.mktemp("rths-py")
    return dss.benchmark_rths(bench, out=out, **KW), out


def test_the_trials_and_summary_equal_the_cli_files(run, bench, cli, tmp_path):
    r, out = run
    cli("benchmark", "rths", "--shared", bench, *CLI_ARGS, "-q", "--out", tmp_path)
    csv = read_csv_exact(tmp_path / "trials.csv")
    assert list(r.trials.columns) == list(csv.columns)
    assert len(r.trials) == 2 * 2
    pd.testing.assert_frame_equal(r.trials, csv, check_dtype=False, check_exact=True)
    # out= wrote the CLI's files, through the same function: the tables, the figures and the
    # folder's manifest, the same names in both folders.
    shown = [f"rths-{w}-case-1-elcentro-trial-0-{s}.png" for s in ("lsc", "nlsc") for w in ("tracking", "floors")]
    assert sorted(os.path.basename(f) for f in r.files) == sorted(["summary.json", "trials.csv", "rths-criteria.png"] + shown)
    assert sorted(os.listdir(out)) == sorted(os.listdir(tmp_path))
    assert ".dss-run.json" in os.listdir(out)
    for f in ["trials.csv", "rths-criteria.png"] + shown:
        assert f in read_json(out / ".dss-run.json")["files"], f
    assert (out / "trials.csv").read_bytes() == (tmp_path / "trials.csv").read_bytes()
    groups = read_json(tmp_path / "summary.json")["groups"]
    assert len(r.summary) == 3 * len(groups) == 3 * 2
    for g in groups:
        for stat in ("median", "p95", "worst"):
            row = r.summary[(r.summary["scheme"] == g["scheme"]) & (r.summary["statistic"] == stat)].iloc[0]
            assert row["trials"] == g["trials"] and row["void"] == g["void"]
            for name, v in zip(g["names"], g[stat]):
                assert (math.isnan(row[name]) and v is None) or row[name] == v, (g["scheme"], stat, name)


def test_the_columns_and_the_draws(run):
    r, _ = run
    t = r.trials
    for c in ["case", "input", "trial", "scheme", "outcome", "void"] + [f"J{i}_{'ms' if i == 1 else 'pct'}" for i in range(1, 10)]:
        assert c in t.columns, c
    assert t["case"].dtype == np.int64 and t["void"].dtype == bool
    assert list(t["trial"]) == [0, 0, 1, 1] and list(t["scheme"]) == ["lsc", "nlsc", "lsc", "nlsc"]
    # The nominal trial draws nothing; the perturbed one draws the plant's parameters, the same
    # for both schemes (one plant per trial).
    k = t["rig.specimen.stiffness"]
    assert k[:2].isna().all() and k[2] == k[3] and np.isfinite(k[2])
    assert (t["J2_pct"] > 0).all()


def test_deterministic_and_the_seed_matters(run, bench):
    r, _ = run
    again = dss.benchmark_rths(bench, **dict(KW, schemes=["nlsc"]))
    nlsc = r.trials[r.trials["scheme"] == "nlsc"].reset_index(drop=True)
    pd.testing.assert_frame_equal(again.trials, nlsc, check_exact=True)
    assert again.files == []
    other = dss.benchmark_rths(bench, **dict(KW, schemes=["nlsc"], seed=8, trials=1))
    assert other.trials["rig.specimen.stiffness"][1] != nlsc["rig.specimen.stiffness"][1]


def test_errors(bench, tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="partitioning case"):
        dss.benchmark_rths(bench, cases=[5], trials=0)
    with pytest.raises(dss.AnalysisError, match="unknown input `quake`"):
        dss.benchmark_rths(bench, inputs=["quake"], trials=0)
    with pytest.raises(ValueError, match="unknown scheme"):
        dss.benchmark_rths(bench, schemes=["pid"], trials=0)
    with pytest.raises(dss.Error) as e:
        dss.benchmark_rths(tmp_path, cases=[1], trials=0)
    assert e.value.file.endswith("case-1.toml")
    monkeypatch.delenv("DSS_SHARED_DIR", raising=False)
    with pytest.raises(ValueError, match="DSS_SHARED_DIR"):
        dss.benchmark_rths(trials=0)


def test_ctrl_c_stops_a_campaign_with_keyboard_interrupt(bench, tmp_path):
    main = threading.get_ident()
    timer = threading.Timer(0.5, lambda: signal.pthread_kill(main, signal.SIGINT))
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # 4 × 201 El Centro runs with a fixed loop within the D/A converter (a loop that
        # saturates it stops every run at 0.2 s, and the campaign would end before the signal):
        # minutes; stopped before the next run after the signal.
        dss.benchmark_rths(bench, inputs=["elcentro"], trials=200, schemes=["lsc"],
                           beta=100, b=25, corner=1000, out=tmp_path / "o")
    stopped = time.perf_counter() - started
    timer.join()
    assert stopped < 30, stopped
    # The folder was claimed and keeps its manifest; the tables were not written.
    names = os.listdir(tmp_path / "o")
    assert ".dss-run.json" in names and "trials.csv" not in names, names


def test_out_with_foreign_files_is_refused_unless_forced(bench, tmp_path):
    (tmp_path / "mine.txt").write_text("x")
    kw = dict(cases=[1], inputs=["chirp"], trials=0, schemes=["lsc"], beta=555, noise=False)
    with pytest.raises(dss.Error, match="mine.txt"):
        dss.benchmark_rths(bench, out=tmp_path, **kw)
    with pytest.warns(UserWarning, match="mine.txt"):
        r = dss.benchmark_rths(bench, out=tmp_path, force=True, plots=False, **kw)
    assert sorted(os.path.basename(f) for f in r.files) == ["summary.json", "trials.csv"]
    assert (tmp_path / "mine.txt").read_text() == "x"
