"""Tethered space-tug: the simulator and the flight controller, from Python.

The Rust crates ``tst-sim`` and ``tst-controller`` through PyO3. Every result is the one
the ``tst-sim`` command line computes for the same scenario, seed and policy.

>>> import tst
>>> s = tst.Scenario.load("scenarios/detumble.toml")       # doctest: +SKIP
>>> r = tst.run(s, policy="offset-reel", seed=1)           # doctest: +SKIP
>>> r.summary["stabilization_time_s"]                      # doctest: +SKIP
37.0
"""

from importlib.metadata import PackageNotFoundError as _NotFound
from importlib.metadata import version as _version

from ._tst import (
    ConfigError,
    Controller,
    RunResult,
    Scenario,
    ScenarioError,
    Sensors,
    SimulationError,
    montecarlo,
    precheck,
    run,
)

try:
    __version__ = _version("tst")
except _NotFound:  # pragma: no cover - run from a source tree
    __version__ = "0+unknown"

__all__ = [
    "ConfigError",
    "Controller",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Sensors",
    "SimulationError",
    "montecarlo",
    "precheck",
    "run",
]
