"""Shared fixtures: the repository, its scenarios and the `tst-sim` binary to compare with.

The binary is `$TST_SIM` when set, else `$CARGO_TARGET_DIR/release/tst-sim` or
`<repo>/target/release/tst-sim`; when none exists it is built once with
`cargo build --release -p tst-sim` (the same command line the README runs).
"""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


def _tst_sim() -> pathlib.Path:
    if os.environ.get("TST_SIM"):
        return pathlib.Path(os.environ["TST_SIM"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "tst-sim"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "tst-sim"], cwd=REPO, check=True
        )
    return exe


@pytest.fixture(scope="session")
def tst_sim():
    return _tst_sim()


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def detumble_path():
    return SCENARIOS / "detumble.toml"


@pytest.fixture(scope="session")
def detumble_text(detumble_path):
    return detumble_path.read_text()
