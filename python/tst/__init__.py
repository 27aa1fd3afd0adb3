"""Tethered space-tug: the simulator and the flight controller, from Python.

The Rust crates ``tst-sim`` and ``tst-controller`` through PyO3. Every result is the one
the ``tst-sim`` command line computes for the same scenario, seed and policy.

>>> import tst
>>> s = tst.Scenario.load("scenarios/detumble.toml")       # doctest: +SKIP
>>> r = tst.run(s, policy="offset-reel", seed=1)           # doctest: +SKIP
>>> r.summary["stabilization_time_s"]                      # doctest: +SKIP
37.0
"""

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
