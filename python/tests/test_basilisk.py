"""The flight controller flown in Basilisk stabilizes the scenario of record (issue 22):
stabilized, within 15 % of `tst-sim run`'s stabilization time, no slack."""

import pathlib
import sys

import pytest

try:
    import Basilisk  # noqa: F401
except ImportError as e:  # only where bsk cannot be installed
    pytest.skip(f"Basilisk (pip install bsk) cannot be imported: {e}", allow_module_level=True)

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "examples"))
import basilisk_tow  # noqa: E402


def test_basilisk_tow_stabilizes(detumble_path):
    r, tel = basilisk_tow.fly(detumble_path, duration_s=300.0, dt=0.01, seed=1, quiet=True)
    ref = r["tst_sim_stabilization_time_s"]
    print(f"Basilisk: stabilized at {r['stabilization_time_s']} s, tst-sim run: {ref} s")
    assert r["stabilized"]
    assert ref is not None
    assert abs(r["stabilization_time_s"] - ref) <= 0.15 * ref
    assert r["slack_s"] == 0.0
    assert r["min_tension_after_10s_n"] >= 2.0
    assert r["min_separation_m"] >= 10.0
    assert len(tel["t"]) == 3001
