#!/usr/bin/env python3
"""A 100-run Monte Carlo campaign from Python, and its success rate over the initial rate.

Notebook style: run it as a script, or paste the cells (`# %%`) into Jupyter. The campaign
is the tumbling scenario (`scenarios/tumbling.toml`, (1, 12, -6) deg/s) with its initial
rate scaled by 1.5 (20.2 deg/s) and the rate's magnitude dispersed by ±60 % instead of its
declared ±10 % (8–32 deg/s), so that the campaign reaches past the edge of what the
controller can stabilize (README, "Known gaps": about 24–26 deg/s); every other dispersion
is the scenario's own. The flight controller is configured from the nominal scenario, as in
`tst-sim montecarlo`.

    python examples/campaign_success.py [--runs 100] [--seed 2718] [--out success.png]
"""

# %%
import argparse
import pathlib

import numpy as np

import tst

REPO = pathlib.Path(__file__).resolve().parents[2]

ap = argparse.ArgumentParser(description="success rate over the initial rate")
ap.add_argument("--scenario", default=str(REPO / "scenarios" / "tumbling.toml"))
ap.add_argument("--rate-scale", type=float, default=1.5,
                help="factor on the scenario's initial rate")
ap.add_argument("--rate-fraction", type=float, default=0.6,
                help="initial rate magnitude dispersion (the scenario declares 0.1)")
ap.add_argument("--runs", type=int, default=100)
ap.add_argument("--seed", type=int, default=2718)
ap.add_argument("--bins", type=int, default=8)
ap.add_argument("--out", default="campaign_success.png")
args = ap.parse_args()

# %% the scenario, faster and with a wider rate dispersion
text = pathlib.Path(args.scenario).read_text()
lines = []
for line in text.splitlines():
    if line.startswith("rate_magnitude_fraction"):
        line = f"rate_magnitude_fraction = {args.rate_fraction}"
    elif line.startswith("initial_rate_deg_s"):
        rate = [float(x) * args.rate_scale for x in line.split("[")[1].split("]")[0].split(",")]
        line = f"initial_rate_deg_s = {rate}"
    lines.append(line)
scenario = tst.Scenario.from_toml("\n".join(lines) + "\n")

# %% the campaign (all cores; a progress line every 10 runs)
def progress(done, total):
    if done % 10 == 0 or done == total:
        print(f"  {done}/{total} runs", flush=True)

runs, summary = tst.montecarlo(scenario, args.runs, args.seed, progress=progress)
print(f"{summary['successes']} of {summary['runs']} runs successful "
      f"({100 * summary['success_rate']:.1f} %, 95 % CI "
      f"[{100 * summary['success_rate_ci95'][0]:.1f}, {100 * summary['success_rate_ci95'][1]:.1f}] %)")

# %% success rate per bin of initial rate magnitude
rate = runs["rate_deg_s"]
ok = runs["success"]
edges = np.linspace(rate.min(), rate.max() + 1e-9, args.bins + 1)
idx = np.digitize(rate, edges) - 1
centres, share, counts = [], [], []
for b in range(args.bins):
    sel = idx == b
    if sel.any():
        centres.append(0.5 * (edges[b] + edges[b + 1]))
        share.append(100.0 * ok[sel].mean())
        counts.append(int(sel.sum()))
for c, s, n in zip(centres, share, counts):
    print(f"  {c:6.2f} deg/s: {s:5.1f} % of {n} runs")

# %% the plot
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(7, 4))
width = 0.9 * (edges[1] - edges[0])
ax.bar(centres, share, width=width, color="tab:blue", alpha=0.7, label="success rate per bin")
ax.scatter(rate, np.where(ok, 102.0, -2.0), s=8, color="k", alpha=0.5,
           label="runs (top: success, bottom: failure)")
for c, s, n in zip(centres, share, counts):
    ax.annotate(f"n={n}", (c, max(s, 0.0) / 2 + 4), ha="center", va="center", fontsize=7)
ax.set_xlabel("initial debris rate relative to O [deg/s]")
ax.set_ylabel("success [%]")
ax.set_ylim(-5, 110)
ax.set_title(f"{scenario.name}: {summary['runs']}-run campaign, seed {args.seed}")
ax.legend(loc="center left", fontsize=8)
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print(f"wrote {args.out}")
