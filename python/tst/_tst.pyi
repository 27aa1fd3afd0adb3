"""Type stubs of the extension module `tst._tst` (PyO3). Every name is re-exported by `tst`."""

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

Policy = Literal["hold", "reel-only", "offset-reel", "offset-reel-truth"]
Integrator = Literal["rk4", "adaptive"]
StrPath = Union[str, "PathLike[str]"]

class ScenarioError(ValueError):
    """A scenario was refused: `field` names the offending field (dotted path), `reason`
    says why; `str(e)` is the command line's message (`scenario field `x`: reason`)."""

    field: str
    reason: str

class ConfigError(ValueError):
    """A controller configuration was refused: `field` names the field, `reason` why."""

    field: str
    reason: str

class SimulationError(RuntimeError):
    """A run or a campaign stopped with an error."""

class Scenario:
    """A validated scenario (a `tst-sim` scenario file)."""

    @staticmethod
    def load(path: StrPath) -> Scenario:
        """Load and validate a scenario file (TOML). Raises `ScenarioError` naming the field."""
    @staticmethod
    def from_toml(text: str) -> Scenario:
        """Parse and validate scenario text (TOML). Raises `ScenarioError` naming the field."""
    @property
    def name(self) -> str:
        """Scenario name."""
    @property
    def tick_s(self) -> float:
        """[s] control tick."""
    @property
    def duration_s(self) -> float:
        """[s] run duration."""
    @property
    def nominal_tension_n(self) -> float:
        """[N] steady towing tension `F m2/(m1+m2)` of the nominal thrust."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario file as a dict (every section, as validated)."""
    def controller_config(self, offset_enabled: bool = True) -> Dict[str, Any]:
        """The flight controller's configuration for this scenario (what `tst-sim run`
        flies), a dict of `tst_controller::Config` fields."""

class RunResult:
    """One finished run."""

    @property
    def telemetry(self) -> Dict[str, npt.NDArray[Any]]:
        """Column name -> NumPy array, one entry per control tick: the columns of
        `telemetry.csv` (SI units, SPEC §6); numbers float64, `mode`, `faults`, `command`,
        `command_result` str."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The fields of `summary.json`."""
    def __len__(self) -> int:
        """Number of telemetry rows."""
    def to_csv(self, path: StrPath) -> None:
        """Write `telemetry.csv` exactly as `tst-sim run` writes it."""
    def write_summary(self, path: StrPath) -> None:
        """Write `summary.json` exactly as `tst-sim run` writes it."""

def run(
    scenario: Scenario,
    policy: Policy = "offset-reel",
    seed: int = 1,
    integrator: Optional[Integrator] = None,
) -> RunResult:
    """Run a scenario once, as `tst-sim run SCENARIO --seed SEED --policy POLICY
    [--integrator I]` does (same rows, same summary). The GIL is released while it runs."""

def montecarlo(
    scenario: Scenario,
    runs: int,
    seed: int,
    jobs: Optional[int] = None,
    policy: Policy = "offset-reel",
    progress: Optional[Callable[[int, int], Any]] = None,
    out: Optional[StrPath] = None,
) -> Tuple[Dict[str, npt.NDArray[Any]], Dict[str, Any]]:
    """A Monte Carlo campaign, as `tst-sim montecarlo` runs it: `(runs, summary)`, the
    runs table (`runs.csv` as column -> NumPy array) and `summary.json` as a dict.
    `progress(done, total)` is called after each run (from worker threads); an exception it
    raises is re-raised at the end. Files go to `out` (kept) or a temporary folder."""

def precheck(
    scenario: Scenario,
    policy: Policy = "offset-reel",
    budget_s: Optional[float] = None,
    robust: bool = True,
    corners: bool = False,
    samples: int = 59,
) -> Dict[str, Any]:
    """The capability pre-check's verdict, as `tst-sim precheck SCENARIO --json
    [--corners | --samples N] [--budget S]` prints it (with `robust`, the verdict over
    `[dispersions]` under `"robust"`: `samples` plants drawn from the box, or its corners)."""

class Controller:
    """The flight controller (`tst_controller::Controller`).

    `config`: a `Scenario` (the configuration `tst-sim run` flies), a dict of `Config`
    fields over the scenario-of-record defaults, or None (those defaults)."""

    def __init__(
        self,
        config: Union[Scenario, Dict[str, Any], None] = None,
        offset_enabled: bool = True,
    ) -> None: ...
    def step(self, inputs: Dict[str, Any]) -> Dict[str, Any]:
        """One tick: `inputs` has every key of `tst_controller::Inputs` (see
        `default_inputs()`); returns `Outputs` (`reel_rate_cmd_m_s`, `offset_cmd_u_m`,
        `offset_cmd_v_m`, `mode`, `telemetry`). Missing keys and wrong types raise
        `TypeError`, out-of-range values `TypeError` or `ValueError`."""
    def reset(self) -> None:
        """Back to the state right after construction."""
    @property
    def config(self) -> Dict[str, Any]:
        """The configuration in force."""
    @staticmethod
    def default_inputs() -> Dict[str, Any]:
        """A template of `step`'s inputs: every key, default (zero, invalid) samples."""

class Sensors:
    """The simulator's sensors and drives of a scenario, for a foreign truth model."""

    def __init__(self, scenario: Scenario, seed: int = 1) -> None: ...
    def sample(self, truth: Dict[str, Any]) -> Dict[str, Any]:
        """Sample the sensors due at `truth["t_s"]`: the controller's inputs of this tick.
        Keys: `t_s`, `q_nb1` (w, x, y, z), `omega_b1_rad_s`, `omega_on_n_rad_s`, `q_nb2`,
        `r21_n_m`, `e_n`, `tension_n`, `len_m`, `len_rate_m_s`, `offset_m`, optional
        `at_min_stop`, `at_max_stop`."""
    def write(self, outputs: Dict[str, Any]) -> Dict[str, Any]:
        """Hand the controller's outputs to the drives; returns what they hold:
        `{"reel_rate_m_s": float, "offset_m": [u, v]}`."""
