#!/usr/bin/env python3
"""Burn-end measures of a `tst-sim run` folder: after the thrust ends at T0 (default 300 s)."""
import csv, json, math, sys
d = sys.argv[1]; t0 = float(sys.argv[2]) if len(sys.argv) > 2 else 300.0
rows = list(csv.DictReader(open(f"{d}/telemetry.csv")))
f = lambda r, k: float(r[k])
after = [r for r in rows if f(r, "t") >= t0]
tick = f(rows[1], "t") - f(rows[0], "t")
sep = min(f(r, "separation") for r in rows)
sep_t = min(after, key=lambda r: f(r, "separation"))["t"]
peak = max(f(r, "tension") for r in after)
tmin = min(f(r, "tension") for r in after)
slack = sum(1 for r in after if f(r, "tension") <= 0.0) * tick
wmax = max(f(r, "w_perp") for r in after)
last = rows[-1]
out = dict(min_separation_m=round(sep, 2), at_s=float(sep_t), peak_tension_after_n=round(peak, 2),
           min_tension_after_n=round(tmin, 2), slack_after_s=round(slack, 1),
           max_w_perp_after_deg_s=round(math.degrees(wmax), 3),
           final_w_perp_deg_s=round(math.degrees(f(last, "w_perp")), 3),
           final_w_par_deg_s=round(math.degrees(f(last, "w_par")), 3),
           final_anchor_angle_deg=round(f(last, "anchor_angle_deg"), 1),
           final_mode=last["mode"], len_range_after_m=[round(min(f(r,"len") for r in after),2), round(max(f(r,"len") for r in after),2)])
try:
    tr = list(csv.DictReader(open(f"{d}/tether.csv")))
    ta = [r for r in tr if float(r["t"]) >= t0]
    out["peak_segment_tension_after_n"] = round(max(float(r["tension_max"]) for r in ta), 2)
    out["some_segment_slack_after_s"] = round(sum(1 for r in ta if float(r["tension_min"]) <= 0.0) * tick, 1)
except FileNotFoundError:
    pass
modes = {}
for r in after:
    modes[r["mode"]] = modes.get(r["mode"], 0) + tick
out["mode_time_after_s"] = {k: round(v, 1) for k, v in modes.items()}
print(json.dumps(out))
