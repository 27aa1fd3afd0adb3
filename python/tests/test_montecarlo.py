"""A small campaign equals the command line's."""

import csv
import json
import math
import subprocess
import threading

import numpy as np
import pytest

import tst


def test_small_campaign_equals_cli(tst_sim, detumble_text, tmp_path):
    text = detumble_text.replace("duration_s = 900.0", "duration_s = 60.0")
    path = tmp_path / "short.toml"
    path.write_text(text)
    out = tmp_path / "cli"
    subprocess.run(
        [str(tst_sim), "montecarlo", str(path), "--runs", "4", "--seed", "2718",
         "--jobs", "2", "--out", str(out), "--no-plots", "--quiet"],
        check=True,
    )
    calls = []
    lock = threading.Lock()

    def progress(done, total):
        with lock:
            calls.append((done, total))

    runs, summary = tst.montecarlo(
        tst.Scenario.from_toml(text), 4, 2718, jobs=2, progress=progress
    )
    assert summary == json.loads((out / "summary.json").read_text())
    with open(out / "runs.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert list(runs) == rows[0]
    for j, name in enumerate(rows[0]):
        col = runs[name]
        vals = [r[j] for r in rows[1:]]
        if col.dtype.kind == "f":
            want = np.array([float(v) if v else math.nan for v in vals])
            assert np.array_equal(col, want, equal_nan=True), name
        elif col.dtype.kind == "b":
            assert list(col) == [v == "true" for v in vals], name
        else:
            assert [str(x) for x in col] == vals, name
    assert sorted(calls) == [(k, 4) for k in range(1, 5)]
    assert list(runs["run"]) == [0, 1, 2, 3]


def test_campaign_errors(detumble_text):
    s = tst.Scenario.from_toml(detumble_text.replace("duration_s = 900.0", "duration_s = 1.0"))
    with pytest.raises(tst.SimulationError):
        tst.montecarlo(s, 0, 1)
    with pytest.raises(ValueError):
        tst.montecarlo(s, 1, 1, jobs=0)
    no_disp = detumble_text.split("[dispersions]")[0].replace("duration_s = 900.0", "duration_s = 1.0")
    with pytest.raises(tst.SimulationError, match="dispersions"):
        tst.montecarlo(tst.Scenario.from_toml(no_disp), 1, 1)

    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        tst.montecarlo(s, 2, 1, jobs=1, progress=boom)
