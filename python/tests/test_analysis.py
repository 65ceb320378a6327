"""dss.design, analyze_stability, rlocus, sweep, identify: the CLI's results, from Python."""

import json

import numpy as np
import pandas as pd
import pytest

import dss
from conftest import EXAMPLE, POOR, read_csv_exact, read_json


def test_design_equals_dss_design_json(cli):
    out = json.loads(cli("design", EXAMPLE, "--json").stdout)
    d = dss.design(EXAMPLE)
    assert d.raw == out
    names = {k for k, v in out.items() if isinstance(v, dict) and "num" in v}
    assert {"G0", "G1", "G2", "Gu", "K_dd", "K_e", "K_sigma_dd"} <= names == set(d.transfer_functions)
    for k in names:
        tf = d.transfer_functions[k]
        np.testing.assert_array_equal(tf.num, out[k]["num"])
        np.testing.assert_array_equal(tf.den, out[k]["den"])
        assert tf.den[0] == 1.0


def test_design_gives_control_transfer_functions():
    control = pytest.importorskip("control")
    d = dss.design(EXAMPLE)
    g = d.control["G0"]
    assert isinstance(g, control.TransferFunction)
    tf = d.transfer_functions["G0"]
    # The same frequency response at 1 Hz as the num/den evaluated by numpy.
    s = 2j * np.pi
    np.testing.assert_allclose(g(s), np.polyval(tf.num, s) / np.polyval(tf.den, s), rtol=1e-12)


def test_unphysical_estimates_are_description_errors_naming_the_override():
    with pytest.raises(dss.DescriptionError) as e:
        dss.design(EXAMPLE, {"design.transfer.a": -1.0})
    assert e.value.key == "design.transfer.a" and "--set design.transfer.a=-1.0" in str(e.value)
    assert issubclass(dss.DesignError, dss.Error)


def test_stability_equals_the_cli(cli):
    out = cli("analyze", "stability", EXAMPLE, "--set", "rig.delay=0.0132", "--json")
    assert out.returncode == 3
    r = dss.analyze_stability(EXAMPLE, {"rig.delay": 0.0132})
    def plain(v):
        return json.loads(json.dumps(v, default=lambda a: a.tolist()))
    assert plain(r) == json.loads(out.stdout)


def test_rlocus_equals_rlocus_json(cli, tmp_path):
    cli("analyze", "rlocus", EXAMPLE, "--n", "20", "--out", tmp_path)
    r = dss.rlocus(EXAMPLE, n=20)
    want = read_json(tmp_path / "rlocus.json")
    assert json.loads(json.dumps(r, default=lambda a: a.tolist())) == want


def test_sweep_equals_sweep_csv(cli, tmp_path):
    cli("sweep", EXAMPLE, "--n", "3", "--schemes", "lsc", "--set", "duration=5", "--no-plots", "--out", tmp_path)
    s = dss.sweep(EXAMPLE, {"duration": 5.0}, n=3, schemes=["lsc"])
    csv = read_csv_exact(tmp_path / "sweep.csv")
    assert len(s.cells) == len(csv) == 9
    for c in ["ix", "iy", "x_multiplier", "y_multiplier", "max_abs_error_m", "sampled_spectral_radius"]:
        np.testing.assert_array_equal(s.cells[c].to_numpy(float), csv[c].to_numpy(float), err_msg=c)
    assert list(s.cells["virtual_stable"]) == list(csv["virtual_stable"])
    assert s.result["virtual_tests"] == 9


def test_sweep_option_errors_are_analysis_errors():
    with pytest.raises(dss.AnalysisError) as e:
        dss.sweep(EXAMPLE, n=0)
    assert e.value.key == "n"


def test_identify_from_a_file_and_from_arrays(cli, tmp_path):
    rec = tmp_path / "id.csv"
    cli("rig", "identify-test", EXAMPLE, "--duration", "30", "--out", rec)
    out = tmp_path / "id"
    cli("identify", rec, "--no-plots", "--out", out)
    want = read_json(out / "identification.json")
    got = dss.identify(rec)
    fragment = got.pop("fragment")
    assert got == want and "[rig.transfer]" in fragment or "transfer" in fragment
    data = read_csv_exact(rec, comment="#")
    meta = read_json(rec.with_suffix(".json"))
    arr = dss.identify(u=data["u_m"], x_p=data["x_p_m"], f_p=data["f_p_N"], sample_time=meta["sample_time_s"],
                       interpolation=meta.get("interpolation"))
    assert arr["transfer"] == want["transfer"] and arr["specimen"] == want["specimen"]


def test_a_malformed_identification_record_is_a_record_error(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t_s,u_m,x_p_m,f_p_N\n0,0,0,0\n0.001,zz,0,0\n")
    with pytest.raises(dss.RecordError) as e:
        dss.identify(p)
    assert e.value.file == str(p) and e.value.line == 3
