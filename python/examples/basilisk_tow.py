#!/usr/bin/env python3
"""The flight controller flown in Basilisk: the scenario of record towed in Basilisk's truth.

Basilisk (``pip install bsk``) is the truth model: the tug and the debris are two
``spacecraft.Spacecraft`` objects on the 800 km orbit, each with Earth's point-mass
gravity (``gravBodyFactory``) and Basilisk's ``GravityGradientEffector``. The tether is
not a Basilisk module: at every dynamics step this script evaluates the tether law of
SPEC §3 (Kelvin–Voigt, unilateral) from the two Basilisk states and applies the force and
the torques about each centre of mass through one ``extForceTorque`` effector per body;
the tug's thrust (20 N along +x_B1) and its ADCS torque (the saturated PD of SPEC §5)
go through the tug's effector too. The winch (rate loop, rate and acceleration limits,
stops) and the offset stage (rate-limited first-order servo) are integrated here at the
dynamics step.

At every control tick (10 Hz) the true state is read from Basilisk's state messages and
handed to ``tst.Sensors`` (the simulator's own device models with the scenario's noise,
quantisation, rates and random streams), whose inputs ``tst.Controller`` (the flight
controller, configured from the scenario as ``tst-sim run`` configures it) turns into the
reel-rate and offset commands; the simulated drives take them (``Sensors.write``).

The initial state is row 0 of ``tst.run`` (SPEC §5's initial state as the simulator builds
it). The script prints the stabilization time (SPEC §5: ω⊥ < 0.2 deg/s and anchor angle
< 5° held to the end) next to ``tst-sim run``'s for the same scenario and seed.

    python examples/basilisk_tow.py [--scenario scenarios/detumble.toml] [--duration 300]
        [--dt 0.01] [--seed 1] [--csv out.csv]
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

import tst

try:
    from Basilisk.simulation import GravityGradientEffector, extForceTorque, spacecraft
    from Basilisk.utilities import RigidBodyKinematics as rbk
    from Basilisk.utilities import SimulationBaseClass, macros, simIncludeGravBody
except ImportError as e:  # pragma: no cover - reported to the caller
    raise SystemExit(f"Basilisk is not installed (pip install bsk): {e}")

REPO = pathlib.Path(__file__).resolve().parents[2]
DEG = math.pi / 180.0
W_PERP_MAX = 0.2 * DEG  # SPEC §5 stabilized: ω⊥ < 0.2 deg/s
ANCHOR_MAX = 5.0 * DEG  # and anchor angle < 5°


# ---------------------------------------------------------------- rotations (Hamilton, w first)
def quat_to_dcm(q):
    """R(q): body vectors into N for q = q_NB = (w, x, y, z)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def dcm_to_quat(m):
    """q = (w, x, y, z) with R(q) = m (Shepperd's method, w >= 0)."""
    tr = np.trace(m)
    k = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q if q[0] >= 0 else -q


def orbital_frame(rc, vc):
    """(R_NO, ω_ON in N) of the LVLH frame of the system centre of mass (point-mass gravity:
    the out-of-plane rate term is zero)."""
    h = np.cross(rc, vc)
    x = rc / np.linalg.norm(rc)
    z = h / np.linalg.norm(h)
    y = np.cross(z, x)
    return np.column_stack([x, y, z]), z * (np.linalg.norm(h) / np.dot(rc, rc))


# ---------------------------------------------------------------- the scenario's parameters
class Plant:
    def __init__(self, scenario: "tst.Scenario"):
        f = scenario.to_dict()
        self.f = f
        self.mu = f["orbit"]["mu_m3_s2"]
        self.m1, self.m2 = f["tug"]["mass_kg"], f["debris"]["mass_kg"]
        self.j1 = np.array(f["tug"]["inertia_kg_m2"], dtype=float)
        self.j2 = np.array(f["debris"]["inertia_kg_m2"], dtype=float)
        self.a1 = np.array(f["tug"]["anchor_b1_m"], dtype=float)
        self.a2 = np.array(f["debris"]["anchor_b2_m"], dtype=float)
        self.m2cols = np.array(f["offset"]["axes_b2"], dtype=float).T  # 3×2, columns u, v
        th = f["tug"]["thrust"]
        self.thrust_n = th["thrust_n"]
        self.thrust_axis = np.array(th["axis_b1"], dtype=float)
        ad = f["tug"].get("adcs") or {}
        self.adcs = bool(ad.get("enabled", False))
        self.kp, self.kd = ad.get("kp_n_m", 0.0), ad.get("kd_n_m_s", 0.0)
        self.tau_max = ad.get("max_torque_n_m", 0.0)
        t = f["tether"]
        self.ea, self.c = t["ea_n"], t["damping_n_s"]
        w = f["winch"]
        self.w_rate, self.w_acc = w["max_rate_m_s"], w["max_accel_m_s2"]
        self.l_min, self.l_max, self.w_tau = w["min_length_m"], w["max_length_m"], w["tau_s"]
        o = f["offset"]
        self.travel, self.o_rate, self.o_tau = o["travel_m"], o["max_rate_m_s"], o["tau_s"]
        # target attitude of the tug in O: x_B = -y_O, y_B = x_O, z_B = z_O
        self.r_ob_target = np.column_stack([[0, -1, 0], [1, 0, 0], [0, 0, 1]]).astype(float)


# ---------------------------------------------------------------- one evaluation of the tether
def body_state(sc):
    s = sc.scStateOutMsg.read()
    r = np.array(s.r_BN_N, dtype=float)
    v = np.array(s.v_BN_N, dtype=float)
    r_bn = np.array(rbk.MRP2C(list(s.sigma_BN)))  # [BN]: N components into B
    w = np.array(s.omega_BN_B, dtype=float)
    return r, v, r_bn.T, w  # R_NB


def tether(p: Plant, b1, b2, length, length_rate, off, off_rate):
    """SPEC §3 tether law: (tension, e_N, F1_N, F2_N, τ1_B1, τ2_B2, ρ)."""
    r1, v1, R1, w1 = b1
    r2, v2, R2, w2 = b2
    p1 = p.a1
    p2 = p.a2 + p.m2cols @ off
    p2dot = p.m2cols @ off_rate
    P1 = r1 + R1 @ p1
    P2 = r2 + R2 @ p2
    P1dot = v1 + R1 @ np.cross(w1, p1)
    P2dot = v2 + R2 @ (np.cross(w2, p2) + p2dot)
    d = P1 - P2
    rho = float(np.linalg.norm(d))
    e = d / rho
    rho_dot = float(e @ (P1dot - P2dot))
    if rho > length:
        kv = p.ea * (rho - length) / length + p.c * (rho_dot * length - rho * length_rate) / length**2
        tension = max(0.0, kv)
    else:
        tension = 0.0
    f1 = -tension * e
    f2 = tension * e
    tau1 = np.cross(p1, R1.T @ f1)
    tau2 = np.cross(p2, R2.T @ f2)
    return tension, e, f1, f2, tau1, tau2, rho, p2


def adcs_torque(p: Plant, b1, rc, vc):
    if not p.adcs:
        return np.zeros(3)
    _, _, R1, w1 = b1
    r_no, w_on = orbital_frame(rc, vc)
    r_target = r_no @ p.r_ob_target
    q_e = dcm_to_quat(r_target.T @ R1)  # target -> body, w >= 0
    w_target_b1 = R1.T @ w_on
    tau = -p.kp * 2.0 * q_e[1:] - p.kd * (w1 - w_target_b1)
    return np.clip(tau, -p.tau_max, p.tau_max)


# ---------------------------------------------------------------- the run
def fly(scenario_path, duration_s=300.0, dt=0.01, seed=1, csv=None, quiet=False):
    scenario = tst.Scenario.load(str(scenario_path))
    p = Plant(scenario)
    tick = scenario.tick_s
    ref = tst.run(scenario, policy="offset-reel", seed=seed)
    t0 = {k: float(v[0]) for k, v in ref.telemetry.items() if v.dtype.kind == "f"}

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("dyn")
    proc.addTask(sim.CreateNewTask("dynTask", macros.sec2nano(dt)))

    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    earth.mu = p.mu

    bodies, effectors = [], []
    for name, mass, inertia, idx in (("tug", p.m1, p.j1, "1"), ("debris", p.m2, p.j2, "2")):
        sc = spacecraft.Spacecraft()
        sc.ModelTag = name
        sc.hub.mHub = mass
        sc.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
        sc.hub.IHubPntBc_B = inertia.tolist()
        q = [t0[f"q{idx}_w"], t0[f"q{idx}_x"], t0[f"q{idx}_y"], t0[f"q{idx}_z"]]
        sc.hub.r_CN_NInit = [[t0[f"r{idx}_{a}"]] for a in "xyz"]
        sc.hub.v_CN_NInit = [[t0[f"v{idx}_{a}"]] for a in "xyz"]
        sc.hub.sigma_BNInit = [[c] for c in rbk.C2MRP(quat_to_dcm(q).T)]
        sc.hub.omega_BN_BInit = [[t0[f"w{idx}_{a}"]] for a in "xyz"]
        grav.addBodiesTo(sc)
        gg = GravityGradientEffector.GravityGradientEffector()
        gg.ModelTag = f"{name}GravityGradient"
        gg.addPlanetName(earth.planetName)
        sc.addDynamicEffector(gg)
        ext = extForceTorque.ExtForceTorque()
        ext.ModelTag = f"{name}Tether"
        sc.addDynamicEffector(ext)
        sim.AddModelToTask("dynTask", sc)
        sim.AddModelToTask("dynTask", gg)
        sim.AddModelToTask("dynTask", ext)
        bodies.append(sc)
        effectors.append(ext)
    sim.InitializeSimulation()

    sensors = tst.Sensors(scenario, seed=seed)
    ctl = tst.Controller(scenario)

    # winch and offset stage (integrated here at the dynamics step)
    length, length_rate = t0["len"], t0["len_rate"]
    off = np.array([t0["off_u"], t0["off_v"]])
    off_rate = np.zeros(2)
    at_min = at_max = False
    reel_cmd, off_cmd = 0.0, np.zeros(2)

    steps_per_tick = int(round(tick / dt))
    n_ticks = int(round(duration_s / tick))
    rows = []
    m = p.m1 + p.m2
    wall = time.time()
    step = 0
    for k in range(n_ticks + 1):
        t = k * tick
        b1, b2 = body_state(bodies[0]), body_state(bodies[1])
        rc = (p.m1 * b1[0] + p.m2 * b2[0]) / m
        vc = (p.m1 * b1[1] + p.m2 * b2[1]) / m
        tension, e, *_rest = tether(p, b1, b2, length, length_rate, off, off_rate)
        rho, p2 = _rest[-2], _rest[-1]
        _, w_on = orbital_frame(rc, vc)
        # SPEC §5 measures, relative to O
        R2 = b2[2]
        e_b2 = R2.T @ e
        w_rel = b2[3] - R2.T @ w_on
        w_par = float(w_rel @ e_b2)
        w_perp = float(np.linalg.norm(w_rel - w_par * e_b2))
        anchor = math.acos(max(-1.0, min(1.0, float(p2 @ e_b2) / np.linalg.norm(p2))))
        truth = {
            "t_s": t,
            "q_nb1": dcm_to_quat(b1[2]).tolist(),
            "omega_b1_rad_s": b1[3].tolist(),
            "omega_on_n_rad_s": w_on.tolist(),
            "q_nb2": dcm_to_quat(R2).tolist(),
            "r21_n_m": (b2[0] - b1[0]).tolist(),
            "e_n": e.tolist(),
            "tension_n": tension,
            "len_m": length,
            "len_rate_m_s": length_rate,
            "offset_m": off.tolist(),
            "at_min_stop": at_min,
            "at_max_stop": at_max,
        }
        inputs = sensors.sample(truth)
        out = ctl.step(inputs)
        held = sensors.write(out)
        reel_cmd, off_cmd = held["reel_rate_m_s"], np.array(held["offset_m"])
        rows.append(
            (t, w_perp, w_par, anchor, tension, length, off[0], off[1], rho,
             float(np.linalg.norm(b1[0] - b2[0])), out["mode"])
        )
        if k == n_ticks:
            break
        for _ in range(steps_per_tick):
            b1, b2 = body_state(bodies[0]), body_state(bodies[1])
            rc = (p.m1 * b1[0] + p.m2 * b2[0]) / m
            vc = (p.m1 * b1[1] + p.m2 * b2[1]) / m
            # actuators: offset servo and winch rate loop (SPEC §3)
            cmd = np.clip(off_cmd, -p.travel, p.travel)
            off_rate = np.clip((cmd - off) / p.o_tau, -p.o_rate, p.o_rate)
            target = max(-p.w_rate, min(p.w_rate, reel_cmd))
            if (at_min and target <= 0) or (at_max and target >= 0):
                acc = 0.0
            else:
                acc = max(-p.w_acc, min(p.w_acc, (target - length_rate) / p.w_tau))
            _, _, f1, f2, tau1, tau2, _, _ = tether(p, b1, b2, length, length_rate, off, off_rate)
            tau_adcs = adcs_torque(p, b1, rc, vc)
            effectors[0].extForce_N = f1.tolist()
            effectors[0].extForce_B = (p.thrust_n * p.thrust_axis).tolist()
            effectors[0].extTorquePntB_B = (tau1 + tau_adcs).tolist()
            effectors[1].extForce_N = f2.tolist()
            effectors[1].extTorquePntB_B = tau2.tolist()
            step += 1
            sim.ConfigureStopTime(macros.sec2nano(step * dt))
            sim.ExecuteSimulation()
            # advance the winch and the stage over the step (explicit, dt ≪ τ)
            off = np.clip(off + off_rate * dt, -p.travel, p.travel)
            length_rate = max(-p.w_rate, min(p.w_rate, length_rate + acc * dt))
            length += length_rate * dt
            at_min, at_max = length <= p.l_min, length >= p.l_max
            if at_min or at_max:
                length = min(max(length, p.l_min), p.l_max)
                length_rate = 0.0
        if not quiet and k % 500 == 0:
            print(f"  t = {t:6.1f} s  ω⊥ {w_perp / DEG:6.3f} deg/s  anchor {anchor / DEG:6.2f}°  "
                  f"T {tension:6.2f} N  mode {out['mode']}", file=sys.stderr)
    wall = time.time() - wall

    cols = ["t", "w_perp", "w_par", "anchor_angle_rad", "tension", "len", "off_u", "off_v",
            "rho", "separation", "mode"]
    tel = {c: np.array([r[i] for r in rows]) for i, c in enumerate(cols)}
    ok = (tel["w_perp"] < W_PERP_MAX) & (tel["anchor_angle_rad"] < ANCHOR_MAX)
    # the earliest tick from which the criterion holds to the end
    stab = None
    if ok[-1]:
        bad = np.nonzero(~ok)[0]
        stab = float(tel["t"][bad[-1] + 1]) if bad.size else float(tel["t"][0])
    after10 = tel["t"] >= 10.0
    result = {
        "duration_s": duration_s,
        "dt_s": dt,
        "stabilized": stab is not None,
        "stabilization_time_s": stab,
        "min_tension_after_10s_n": float(tel["tension"][after10].min()),
        "peak_tension_n": float(tel["tension"].max()),
        "slack_s": float(np.count_nonzero(tel["tension"] <= 0.0) * tick),
        "min_separation_m": float(tel["separation"].min()),
        "final_w_perp_deg_s": float(tel["w_perp"][-1] / DEG),
        "final_w_par_deg_s": float(tel["w_par"][-1] / DEG),
        "wall_s": wall,
        "tst_sim_stabilization_time_s": ref.summary["stabilization_time_s"],
        "tst_sim_slack_s": ref.summary["slack_s"],
    }
    if csv:
        with open(csv, "w") as fh:
            fh.write(",".join(cols) + "\n")
            for r in rows:
                fh.write(",".join(str(x) for x in r) + "\n")
    return result, tel


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "detumble.toml"))
    ap.add_argument("--duration", type=float, default=300.0, help="[s] simulated time (≥ 300)")
    ap.add_argument("--dt", type=float, default=0.01, help="[s] Basilisk dynamics step")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--csv", help="write the Basilisk run's measures here")
    a = ap.parse_args(argv)
    r, _ = fly(a.scenario, a.duration, a.dt, a.seed, a.csv)
    fmt = lambda x: "never" if x is None else f"{x:.1f} s"  # noqa: E731
    print(f"Basilisk truth ({a.duration:.0f} s, dynamics step {a.dt} s, {r['wall_s']:.0f} s wall):")
    print(f"  stabilized at {fmt(r['stabilization_time_s'])}   (tst-sim run: "
          f"{fmt(r['tst_sim_stabilization_time_s'])})")
    ref = r["tst_sim_stabilization_time_s"]
    if ref and r["stabilization_time_s"] is not None:
        print(f"  difference {100 * (r['stabilization_time_s'] - ref) / ref:+.1f} %")
    print(f"  tension after 10 s ≥ {r['min_tension_after_10s_n']:.2f} N, peak "
          f"{r['peak_tension_n']:.2f} N, slack {r['slack_s']:.1f} s, min separation "
          f"{r['min_separation_m']:.2f} m; final ω⊥ {r['final_w_perp_deg_s']:.3f} deg/s, "
          f"ω∥ {r['final_w_par_deg_s']:.3f} deg/s")
    return 0 if r["stabilized"] else 1


if __name__ == "__main__":
    sys.exit(main())
