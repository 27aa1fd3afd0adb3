//! Wall time of each model on the scenario of record (`cargo run --release -p tst-sim
//! --example model_speed`): the same RK4 step and control tick as the scenario, hold
//! commands, 900 s. Prints the table of `docs/reduced_models.md` §7.

use std::path::PathBuf;
use std::time::Instant;

use nalgebra::SVector;
use tst_sim::integrate::{Integrator, OdeSystem};
use tst_sim::model::{Model, StateVec, N_EVENTS};
use tst_sim::reduced::{Planar, PointPoint, PointRigid, ReducedModel, ReferenceOrbit};
use tst_sim::scenario::Scenario;

/// [s] wall time and right-hand-side evaluations of one run, best of `repeats`.
fn time<S: OdeSystem<D, N_EVENTS> + Clone, const D: usize>(
    scenario: &Scenario,
    sys: &S,
    y0: SVector<f64, D>,
    repeats: u32,
) -> (f64, u64) {
    let tick = scenario.tick_s();
    let n_ticks = (scenario.file.duration_s / tick).round() as u64;
    let mut best = (f64::INFINITY, 0);
    for _ in 0..repeats {
        let mut sys = sys.clone();
        let mut y = y0;
        let mut integ: Integrator = scenario.integrator();
        let start = Instant::now();
        let mut evals = 0;
        for k in 0..n_ticks {
            let (t0, t1) = (k as f64 * tick, (k + 1) as f64 * tick);
            match integ.advance(&mut sys, t0, &mut y, t1) {
                Ok(st) => evals += st.rhs_evals,
                Err(e) => {
                    eprintln!("integration failed: {e}");
                    return (f64::NAN, 0);
                }
            }
        }
        let wall = start.elapsed().as_secs_f64();
        std::hint::black_box(&y);
        if wall < best.0 {
            best = (wall, evals);
        }
    }
    best
}

fn main() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/detumble.toml");
    let scenario = match Scenario::load(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return;
        }
    };
    let params = scenario.model_params();
    let y0: StateVec = scenario.initial_state();
    let orbit = ReferenceOrbit::of_full(&params, &y0, 0.0);
    let repeats = 3;

    let full = {
        let mut m = Model::new(params.clone());
        m.sync_modes(&y0);
        m
    };
    let (t_full, e_full) = time(&scenario, &full, y0, repeats);

    let pr = PointRigid::new(params.clone(), orbit);
    let (t_pr, e_pr) = time(&scenario, &pr, pr.from_full(&y0, 0.0), repeats);
    let pp = PointPoint::new(params.clone(), orbit);
    let (t_pp, e_pp) = time(&scenario, &pp, pp.from_full(&y0, 0.0), repeats);
    let pl = Planar::new(params.clone(), orbit);
    let (t_pl, e_pl) = time(&scenario, &pl, pl.from_full(&y0, 0.0), repeats);

    println!(
        "scenario {}: {} s, {:?} step {} s, best of {repeats}",
        scenario.name(),
        scenario.file.duration_s,
        scenario.file.integrator.kind,
        scenario.tick_s() / f64::from(scenario.file.integrator.substeps)
    );
    println!(
        "| model | state | wall time [ms] | RHS evaluations | µs per RHS | speed-up vs full |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, dim, t, e) in [
        ("full 3-D", 32, t_full, e_full),
        ("point–rigid", 17, t_pr, e_pr),
        ("planar rigid–rigid", 12, t_pl, e_pl),
        ("point–point", 8, t_pp, e_pp),
    ] {
        println!(
            "| {name} | {dim} | {:.1} | {e} | {:.3} | {:.1}× |",
            t * 1e3,
            t * 1e6 / e as f64,
            t_full / t
        );
    }
}
