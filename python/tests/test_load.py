"""dss.load: a description from a path, a TOML string or a dict, with overrides; its errors."""

import pytest

import dss
from conftest import EXAMPLE


def test_load_path_string_dict_agree():
    a = dss.load(EXAMPLE)
    b = dss.load(EXAMPLE.read_text(), base_dir=EXAMPLE.parent)
    c = dss.load(a.to_dict(), base_dir=EXAMPLE.parent)
    assert a.to_dict() == b.to_dict() == c.to_dict()
    assert a.origin == str(EXAMPLE) and b.origin == "<string>" and c.origin == "<dict>"
    assert a.scheme == "nlsc" and a.sample_time == 0.001


def test_overrides_as_list_dict_and_on_a_description():
    d = dss.load(EXAMPLE, ["controller.beta=80", "rig.delay=0.004"])
    assert d.to_dict()["controller"]["beta"] == 80.0 and d.delay == 0.004
    e = dss.load(EXAMPLE, {"controller.beta": 80, "rig.delay": 0.004}, scheme="lsc")
    assert e.to_dict()["controller"]["beta"] == 80.0 and e.scheme == "lsc"
    f = dss.load(d, {"rig.delay": 0.005})
    assert f.delay == 0.005 and f.overrides == ["controller.beta=80", "rig.delay=0.004", "rig.delay=0.005"]
    assert dss.load(f.to_toml(), base_dir=EXAMPLE.parent).to_dict() == f.to_dict()


def test_a_bad_value_names_file_line_and_key(tmp_path):
    text = EXAMPLE.read_text()
    assert "sample_time = 0.001" in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace("sample_time = 0.001", "sample_time = -0.001", 1))
    with pytest.raises(dss.DescriptionError) as e:
        dss.load(p)
    line = 1 + text.split("sample_time = 0.001")[0].count("\n")
    assert e.value.file == str(p) and e.value.key == "sample_time" and e.value.line == line
    assert str(p) in str(e.value) and f"line {line}" in str(e.value)


def test_syntax_unknown_keys_and_overrides_are_description_errors(tmp_path):
    with pytest.raises(dss.DescriptionError) as e:
        dss.load("sample_time = = 1\n")
    assert e.value.file == "<string>" and e.value.line == 1
    with pytest.raises(dss.DescriptionError, match="no_such_key"):
        dss.load(EXAMPLE, ["no_such_key=1"])
    with pytest.raises(dss.DescriptionError) as e:
        dss.load(EXAMPLE, ["controller.beta=-5"])
    assert e.value.key == "controller.beta" and "--set controller.beta=-5" in str(e.value)
    with pytest.raises(dss.DescriptionError, match="cannot read"):
        dss.load(tmp_path / "absent.toml")
    assert issubclass(dss.DescriptionError, dss.Error) and issubclass(dss.Error, Exception)


def test_help_shows_docstrings():
    assert "TOML" in dss.load.__doc__ and "DescriptionError" in dss.load.__doc__
    assert "GIL" in dss.simulate.__doc__
    assert dss.Description.__doc__ and dss.Motion.load.__doc__
    assert "campaign" in dss.__doc__
