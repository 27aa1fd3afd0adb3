"""tst.run and tst.precheck equal the command line's results."""

import csv
import json
import math
import subprocess

import numpy as np
import pytest

import tst

# fields of summary.json that measure the machine, not the run
WALL_CLOCK = {"wall_time_s", "real_time_factor"}


@pytest.fixture(scope="module")
def cli_run(tst_sim, detumble_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    subprocess.run(
        [str(tst_sim), "run", str(detumble_path), "--out", str(out), "--no-plots",
         "--quiet", "--seed", "1", "--policy", "offset-reel"],
        check=True,
    )
    return out


@pytest.fixture(scope="module")
def py_run(detumble_path):
    return tst.run(tst.Scenario.load(str(detumble_path)), policy="offset-reel", seed=1)


def test_summary_equals_cli(cli_run, py_run):
    cli = json.loads((cli_run / "summary.json").read_text())
    py = py_run.summary
    assert set(py) == set(cli)
    for k in set(cli) - WALL_CLOCK:
        assert py[k] == cli[k], k
    # the headline numbers, to the digit
    assert py["stabilized"] is True
    assert py["stabilization_time_s"] == cli["stabilization_time_s"]
    assert py["slack_s"] == 0.0


def test_telemetry_equals_cli(cli_run, py_run, tmp_path):
    # byte for byte through to_csv
    mine = tmp_path / "telemetry.csv"
    py_run.to_csv(str(mine))
    assert mine.read_bytes() == (cli_run / "telemetry.csv").read_bytes()
    # and value for value in the dict of NumPy arrays
    with open(cli_run / "telemetry.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    tel = py_run.telemetry
    assert list(tel) == header
    assert len(py_run) == len(body) == 9001
    for j, name in enumerate(header):
        col = tel[name]
        assert len(col) == len(body)
        if col.dtype.kind == "f":
            want = np.array([float(r[j]) if r[j] else math.nan for r in body])
            assert np.array_equal(col, want, equal_nan=True), name
        else:
            assert [str(x) for x in col] == [r[j] for r in body], name
    assert tel["t"][-1] == 900.0
    assert tel["mode"][0] == "standby"


def test_policies_and_integrator(detumble_text):
    s = tst.Scenario.from_toml(detumble_text.replace("duration_s = 900.0", "duration_s = 5.0"))
    hold = tst.run(s, policy="hold")
    assert hold.summary["policy"] == "hold"
    assert set(hold.telemetry["mode"]) == {"hold"}
    adaptive = tst.run(s, integrator="adaptive", seed=3)
    assert adaptive.summary["integrator"] == "adaptive"
    assert adaptive.summary["seed"] == 3
    with pytest.raises(ValueError, match="policy"):
        tst.run(s, policy="chase")
    with pytest.raises(ValueError, match="integrator"):
        tst.run(s, integrator="euler")


@pytest.mark.parametrize(
    "flags,kwargs",
    [([], {}), (["--corners"], {"corners": True}), (["--samples", "8", "--budget", "90"], {"samples": 8, "budget_s": 90.0})],
)
def test_precheck_equals_cli(tst_sim, detumble_path, flags, kwargs):
    cli = json.loads(
        subprocess.run(
            [str(tst_sim), "precheck", str(detumble_path), "--json", *flags],
            check=True, capture_output=True, text=True,
        ).stdout
    )
    py = tst.precheck(tst.Scenario.load(str(detumble_path)), **kwargs)
    assert py == cli


def test_precheck_belief_only(tst_sim, detumble_path):
    cli = json.loads(
        subprocess.run(
            [str(tst_sim), "precheck", str(detumble_path), "--json", "--belief-only"],
            check=True, capture_output=True, text=True,
        ).stdout
    )
    belief = tst.precheck(tst.Scenario.load(str(detumble_path)), robust=False)
    assert belief == cli
    assert "robust" not in belief
    assert belief["scenario"] == "detumble"
    with pytest.raises(tst.SimulationError):
        tst.precheck(tst.Scenario.load(str(detumble_path)), samples=0)
