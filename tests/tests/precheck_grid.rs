//! The capability pre-check against simulated outcomes on a grid of cases: initial rate
//! magnitude and direction, thrust (hence tension), offset travel and debris inertia.
//! The verdict "stabilizable within the budget" must agree with the closed-loop outcome in
//! at least 90% of the cases (issue: capability pre-check validated).

use nalgebra::Vector3;
use tst_sim::scenario::Scenario;
use tst_sim::sim::Policy;
use tst_tests::{load, run};

const BUDGET_S: f64 = 240.0;

struct Case {
    rate_deg_s: f64,
    dir_deg: f64,
    thrust_n: f64,
    travel_m: f64,
    inertia_scale: f64,
}

fn case(rate_deg_s: f64, dir_deg: f64, thrust_n: f64, travel_m: f64, inertia_scale: f64) -> Case {
    Case {
        rate_deg_s,
        dir_deg,
        thrust_n,
        travel_m,
        inertia_scale,
    }
}

/// The grid is laid out by dimension (not by outcome): it spans from easy cases well inside
/// the pendulum's well to tumbles the reel cannot follow over the top, weak thrust, short
/// travel, heavy debris and combinations, so that both verdicts are well represented.
fn grid() -> Vec<Case> {
    let mut v = Vec::new();
    // rate magnitude × direction at the nominal hardware
    for &rate in &[2.0, 8.0, 14.0, 18.0, 22.0, 26.0, 32.0, 40.0] {
        for &dir in &[0.0, 135.0, 250.0] {
            v.push(case(rate, dir, 20.0, 0.5, 1.0));
        }
    }
    // thrust (tension), offset travel and inertia, each at a gentle and a fast rate
    for &rate in &[6.0, 16.0] {
        for &thrust in &[8.0, 12.0, 30.0, 40.0] {
            v.push(case(rate, 30.0, thrust, 0.5, 1.0));
        }
        for &travel in &[0.1, 0.2, 0.35] {
            v.push(case(rate, 30.0, 20.0, travel, 1.0));
        }
    }
    for &rate in &[4.0, 12.0] {
        for &js in &[0.6, 1.6, 2.5, 3.5] {
            v.push(case(rate, 30.0, 20.0, 0.5, js));
        }
    }
    // combinations
    for &(rate, thrust, travel, js) in &[
        (8.0, 10.0, 0.25, 1.3),
        (20.0, 10.0, 0.25, 1.3),
        (8.0, 30.0, 0.5, 0.8),
        (20.0, 30.0, 0.5, 0.8),
        (12.0, 15.0, 0.4, 2.0),
        (6.0, 6.0, 0.5, 1.0),
        (10.0, 25.0, 0.15, 2.5),
        (30.0, 40.0, 0.5, 0.7),
        (16.0, 40.0, 0.2, 1.5),
        (4.0, 10.0, 0.1, 3.0),
    ] {
        v.push(case(rate, 100.0, thrust, travel, js));
    }
    v
}

fn scenario_for(base: &Scenario, c: &Case) -> Scenario {
    let mut f = base.file.clone();
    f.duration_s = BUDGET_S + 60.0;
    // the rate lies perpendicular to the tether (debris x) at angle `dir` in the y–z plane,
    // plus the record's small axial component
    let d = c.dir_deg.to_radians();
    f.debris.initial_rate_deg_s = [0.3, c.rate_deg_s * d.cos(), c.rate_deg_s * d.sin()];
    f.tug.thrust.thrust_n = c.thrust_n;
    f.offset.travel_m = c.travel_m;
    for row in f.debris.inertia_kg_m2.iter_mut() {
        for x in row.iter_mut() {
            *x *= c.inertia_scale;
        }
    }
    Scenario::from_file(f).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn precheck_verdict_agrees_with_the_simulated_outcome_in_at_least_90_percent_of_cases() {
    let base = load("detumble.toml");
    let cases = grid();
    assert!(cases.len() >= 50, "{} cases", cases.len());
    let (mut tp, mut tn, mut fp, mut fn_) = (0, 0, 0, 0);
    let mut lines = Vec::new();
    for c in &cases {
        let s = scenario_for(&base, c);
        let cfg = tst_sim::flight::controller_config(&s, true);
        let w = Vector3::from(s.file.debris.initial_rate_deg_s).map(|x| x.to_radians() as f32);
        // the towing equilibrium direction: the tether along the anchor
        let e = Vector3::new(1.0f32, 0.0, 0.0);
        let report = tst_controller::precheck(&cfg, w, e, cfg.nominal_tension_n(), BUDGET_S as f32);
        let out = run(&s, Policy::OffsetReel, 1);
        let sim_ok = out
            .summary
            .stabilization_time_s
            .is_some_and(|t| t <= BUDGET_S);
        let pred_ok = report.stabilizable_within_budget;
        match (pred_ok, sim_ok) {
            (true, true) => tp += 1,
            (false, false) => tn += 1,
            (true, false) => fp += 1,
            (false, true) => fn_ += 1,
        }
        lines.push(format!(
            "| {:.0} | {:.0} | {:.0} | {:.2} | {:.1} | {} ({:.0} s) | {} ({}) |",
            c.rate_deg_s,
            c.dir_deg,
            c.thrust_n,
            c.travel_m,
            c.inertia_scale,
            if pred_ok { "yes" } else { "no" },
            report.time_to_stabilize_s.min(99999.0),
            if sim_ok { "yes" } else { "no" },
            out.summary
                .stabilization_time_s
                .map_or("never".to_string(), |t| format!("{t:.0} s")),
        ));
    }
    let n = cases.len();
    let agree = (tp + tn) as f64 / n as f64;
    println!("| ω⊥0 [deg/s] | direction [deg] | thrust [N] | travel [m] | inertia × | pre-check: within {BUDGET_S} s | simulated |");
    println!("|---|---|---|---|---|---|---|");
    for l in &lines {
        println!("{l}");
    }
    println!("\nconfusion (rows: pre-check, columns: simulation), {n} cases");
    println!("| | sim yes | sim no |\n|---|---|---|\n| pre-check yes | {tp} | {fp} |\n| pre-check no | {fn_} | {tn} |");
    println!("agreement {:.1}%", 100.0 * agree);
    assert!(
        tp > 0 && tn > 0,
        "the grid must contain both outcomes (tp {tp}, tn {tn})"
    );
    assert!(agree >= 0.9, "agreement {:.1}% < 90%", 100.0 * agree);
}

#[test]
#[ignore]
fn diag_axial() {
    let s = load("detumble.toml");
    let mut sim = tst_sim::sim::Simulation::new(
        &s,
        tst_sim::sim::RunOptions {
            seed: 1,
            policy: Policy::OffsetReel,
        },
    )
    .unwrap();
    let f = &s.file;
    let j = nalgebra::Matrix3::from_fn(|r, c| f.debris.inertia_kg_m2[r][c]);
    let a2 = Vector3::new(1.2, 0.0, 0.0);
    let mut prev = "";
    let mut n = 0;
    while !sim.finished() && n < 2000 {
        let row = sim.step().unwrap();
        let o = *sim.last_outputs().unwrap();
        let tel = o.telemetry;
        let e = Vector3::new(row.e2_x, row.e2_y, row.e2_z);
        // relative rate truth: w_par along e
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            row.q2_w, row.q2_x, row.q2_y, row.q2_z,
        ));
        let w = Vector3::new(row.w2_x, row.w2_y, row.w2_z);
        let l_e = (j * w).dot(&e);
        let wr = Vector3::from(tel.omega_rel_b2_est_rad_s).map(|x| x as f64);
        let ee = Vector3::from(tel.e_b2_est).map(|x| x as f64);
        let m1 = f.tug.mass_kg;
        let m2 = f.debris.mass_kg;
        let r1 = Vector3::new(row.r1_x, row.r1_y, row.r1_z);
        let r2 = Vector3::new(row.r2_x, row.r2_y, row.r2_z);
        let v1 = Vector3::new(row.v1_x, row.v1_y, row.v1_z);
        let v2 = Vector3::new(row.v2_x, row.v2_y, row.v2_z);
        let rc = (r1 * m1 + r2 * m2) / (m1 + m2);
        let vc = (v1 * m1 + v2 * m2) / (m1 + m2);
        let w_on = rc.cross(&vc) / rc.norm_squared();
        let q1 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            row.q1_w, row.q1_x, row.q1_y, row.q1_z,
        ));
        let p1 = r1 + q1 * Vector3::new(-1.0, 0.0, 0.0);
        let u_b2 = q.inverse_transform_vector(&(p1 - r2)).normalize();
        let w_rel_true = w - q.inverse_transform_vector(&w_on);
        let west = Vector3::from(tel.omega_b2_est_rad_s).map(|x| x as f64);
        if row.mode != prev || (n == 3 && (row.t * 10.0).round() as i64 % 20 == 0) {
            println!(
                "t {:.1} {} Le/eJe {:.4} Le/aJa {:.4} Lu/aJa {:.4} Lrel.u/aJa {:.4} w_par {:.4} | est (Jwr).e/eJe {:.4} (Jwr).e/aJa {:.4} e_err {:.3} w_err {:?} ang {:.1} pre {:.4}",
                row.t, row.mode,
                (l_e / e.dot(&(j * e))).to_degrees(),
                (l_e / 900.0).to_degrees(),
                ((j*w).dot(&u_b2) / 900.0).to_degrees(),
                ((j*w_rel_true).dot(&u_b2) / 900.0).to_degrees(),
                row.w_par.to_degrees(),
                ((j * wr).dot(&ee) / ee.dot(&(j * ee))).to_degrees(),
                ((j * wr).dot(&ee) / 900.0).to_degrees(),
                (ee.angle(&e)).to_degrees(),
                ((west - w)*57.3).iter().map(|x| (x*1000.0).round()/1000.0).collect::<Vec<_>>(),
                row.anchor_angle_deg,
                (tel.precheck.residual_axial_spin_rad_s as f64).to_degrees(),
            );
        }
        if row.mode != prev {
            n += 1;
        }
        prev = row.mode;
        if row.t > 120.0 {
            break;
        }
    }
}

#[test]
#[ignore]
fn diag_tumble() {
    let base = load("detumble.toml");
    let rate: f64 = std::env::var("RATE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24.0);
    let dir: f64 = std::env::var("DIR")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let thrust: f64 = std::env::var("THRUST")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let travel: f64 = std::env::var("TRAVEL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.5);
    let js: f64 = std::env::var("JS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let c = Case {
        rate_deg_s: rate,
        dir_deg: dir,
        thrust_n: thrust,
        travel_m: travel,
        inertia_scale: js,
    };
    let s = scenario_for(&base, &c);
    let out = run(&s, Policy::OffsetReel, 1);
    let f = &s.file;
    let j = nalgebra::Matrix3::from_fn(|r, c| f.debris.inertia_kg_m2[r][c]);
    let mut last_t = -1.0;
    for r in &out.rows {
        if r.t - last_t >= 2.0 - 1e-9 {
            last_t = r.t;
            let e = Vector3::new(r.e2_x, r.e2_y, r.e2_z);
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                r.q2_w, r.q2_x, r.q2_y, r.q2_z,
            ));
            let _ = q;
            let w = Vector3::new(r.w2_x, r.w2_y, r.w2_z);
            let wp = w - e * w.dot(&e);
            let ke = 0.5 * wp.dot(&(j * wp));
            let pe = f.tug.thrust.thrust_n * 1200.0 / 1800.0
                * 1.2
                * (1.0 - (r.anchor_angle_deg.to_radians()).cos());
            println!("t {:5.1} {:9} wperp {:6.2} ang {:6.1} E {:7.2} T {:6.1} u {:5.2} v {:5.2} ldot {:5.2} len {:5.1}",
                r.t, r.mode, r.w_perp.to_degrees(), r.anchor_angle_deg, ke + pe, r.tension, r.off_u, r.off_v, r.len_rate, r.len);
        }
    }
    println!("stab {:?}", out.summary.stabilization_time_s);
}

#[test]
#[ignore]
fn diag_sweep() {
    let base = load("detumble.toml");
    let mut lines = String::new();
    for &rate in &[4.0, 10.0, 16.0, 22.0, 28.0, 36.0, 45.0] {
        for &dir in &[0.0, 90.0, 200.0] {
            for &thrust in &[5.0, 10.0, 20.0, 40.0] {
                for &travel in &[0.1, 0.25, 0.5] {
                    for &js in &[0.5, 1.0, 2.0, 3.0] {
                        let c = Case {
                            rate_deg_s: rate,
                            dir_deg: dir,
                            thrust_n: thrust,
                            travel_m: travel,
                            inertia_scale: js,
                        };
                        let s = scenario_for(&base, &c);
                        let cfg = tst_sim::flight::controller_config(&s, true);
                        let w = Vector3::from(s.file.debris.initial_rate_deg_s)
                            .map(|x| x.to_radians() as f32);
                        let r = tst_controller::precheck(
                            &cfg,
                            w,
                            Vector3::x(),
                            cfg.nominal_tension_n(),
                            BUDGET_S as f32,
                        );
                        let out = run(&s, Policy::OffsetReel, 1);
                        let st = out.summary.stabilization_time_s.unwrap_or(-1.0);
                        lines += &format!(
                            "{rate} {dir} {thrust} {travel} {js} {} {} {} {} {:.1} {:.1} {}\n",
                            r.energy_j,
                            r.capture_energy_j,
                            r.time_to_stabilize_s,
                            r.tension_used_n,
                            st,
                            out.summary.slack_after_10s_s,
                            out.summary.peak_tension_n
                        );
                    }
                }
            }
        }
    }
    std::fs::write("/tmp/sweep.txt", lines).unwrap();
}
