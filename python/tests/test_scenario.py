"""Scenario errors: a Python exception naming the field, with the command line's message."""

import subprocess

import pytest

import tst


def cli_error(tst_sim, path):
    p = subprocess.run([str(tst_sim), "check", str(path)], capture_output=True, text=True)
    assert p.returncode == 2
    line = p.stderr.strip()
    assert line.startswith("error: ")
    return line[len("error: "):]


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("mass_kg = 1200.0", "mass_kg = -1200.0", "debris.mass_kg"),
        ("[tether]", "[tether]\nlenght_m = 40.0", "tether.lenght_m"),
        ("ea_n = 5.0e4", 'ea_n = "stiff"', "tether.ea_n"),
        ("duration_s = 900.0", "", "duration_s"),
    ],
)
def test_error_names_field_like_cli(tst_sim, tmp_path, detumble_text, old, new, field):
    text = detumble_text.replace(old, new, 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(tst.ScenarioError) as e:
        tst.Scenario.from_toml(text)
    assert e.value.field == field
    assert str(e.value) == cli_error(tst_sim, bad)
    assert isinstance(e.value, ValueError)
    with pytest.raises(tst.ScenarioError) as e2:
        tst.Scenario.load(str(bad))
    assert str(e2.value) == str(e.value)


def test_syntax_and_missing_file(tmp_path):
    with pytest.raises(tst.ScenarioError) as e:
        tst.Scenario.from_toml("name = ")
    assert e.value.field == "<file>"
    with pytest.raises(tst.ScenarioError, match="cannot read"):
        tst.Scenario.load(str(tmp_path / "nope.toml"))
    with pytest.raises(TypeError):
        tst.Scenario.from_toml(42)


def test_scenario_accessors(detumble_path):
    s = tst.Scenario.load(str(detumble_path))
    assert (s.name, s.tick_s, s.duration_s) == ("detumble", 0.1, 900.0)
    assert abs(s.nominal_tension_n - 20.0 * 1200.0 / 1800.0) < 1e-12
    d = s.to_dict()
    assert d["debris"]["anchor_b2_m"] == [1.2, 0.0, 0.0]
    cfg = s.controller_config()
    assert cfg["offset_enabled"] is True and cfg["tick_s"] == pytest.approx(0.1)
    assert s.controller_config(offset_enabled=False)["offset_enabled"] is False
