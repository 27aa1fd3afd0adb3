"""The README's "From Python" example and the campaign example run (matplotlib, headless)."""

import os
import pathlib
import re
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parents[1]

matplotlib = pytest.importorskip("matplotlib", reason="matplotlib is not installed")


def test_readme_example(repo, tst_sim, tmp_path, monkeypatch):
    text = (repo / "README.md").read_text()
    section = text[text.index("## From Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 10
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(repo)
    out = tmp_path / "w_perp.png"
    monkeypatch.setattr(plt, "show", lambda: plt.savefig(out))
    env = {}
    exec(compile(code, "README.md", "exec"), env)
    assert out.stat().st_size > 0
    cli = tmp_path / "cli"
    subprocess.run(
        [str(tst_sim), "run", "scenarios/detumble.toml", "--quiet", "--no-plots", "--out", str(cli)],
        check=True, cwd=repo,
    )
    import json

    want = json.loads((cli / "summary.json").read_text())["stabilization_time_s"]
    assert env["r"].summary["stabilization_time_s"] == want
    plt.close("all")


def test_campaign_example(tmp_path):
    out = tmp_path / "success.png"
    p = subprocess.run(
        [sys.executable, str(HERE / "examples" / "campaign_success.py"), "--runs", "6",
         "--bins", "3", "--out", str(out)],
        capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"), timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert "of 6 runs successful" in p.stdout
    assert out.stat().st_size > 0
