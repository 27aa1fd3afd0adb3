//! Benchmarks of the truth simulator on the scenario of record (`scenarios/detumble.toml`):
//! the full model's right-hand side, one RK4 step, one adaptive step, one controller
//! `step` on the host, the whole 900 s run with the controller in the loop, and a Monte
//! Carlo campaign of the tumbling case (runs per second, one thread).
//!
//! `cargo bench -p tst-sim --bench sim` (single thread; figures in `docs/performance.md`).
//! Compare against a saved baseline with `-- --save-baseline NAME` / `-- --baseline NAME`;
//! the committed baseline (`sim/benches/baseline/`, docs/performance.md) is restored with
//! `bash sim/benches/baseline/restore.sh`, then `-- --baseline committed`. Wall times vary on
//! a shared machine: `.ci/instructions` prints the instruction counts, which do not.

use std::cell::RefCell;
use std::hint::black_box;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use tst_controller::{Controller, Inputs, Outputs};
use tst_sim::flight::Policy;
use tst_sim::flight::{controller_config, runner, FlightComputer, SimRunner, TickError};
use tst_sim::integrate::{AdaptiveConfig, DormandPrince, OdeSystem, Rk4};
use tst_sim::model::{Model, StateVec};
use tst_sim::montecarlo::{run_campaign, Campaign};
use tst_sim::scenario::Scenario;
use tst_sim::sim::{RunOptions, SimError, Simulation};

fn scenario() -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/detumble.toml");
    match Scenario::load(&p) {
        Ok(s) => s,
        Err(e) => panic!("{}: {e}", p.display()),
    }
}

const OPTIONS: RunOptions = RunOptions {
    seed: 1,
    policy: Policy::OffsetReel,
};

/// The model and state of the scenario of record after `t_s` seconds of closed loop, so
/// the benchmarks see a representative state (taut tether, offset moving, ADCS working).
fn warm_state(s: &Scenario, t_s: f64) -> (Model, StateVec, f64) {
    let mut sim = match Simulation::new(s, OPTIONS) {
        Ok(sim) => sim,
        Err(e) => panic!("{e}"),
    };
    while sim.time_s() < t_s {
        if let Err(e) = sim.step() {
            panic!("{e}");
        }
    }
    let mut model = sim.model().clone();
    model.begin(sim.time_s(), sim.state());
    (model, *sim.state(), sim.time_s())
}

/// Records the controller inputs of every tick while the SIL runner closes the loop.
struct Recorder {
    runner: SimRunner,
    inputs: Rc<RefCell<Vec<Inputs>>>,
}

impl FlightComputer for Recorder {
    fn tick(&mut self) -> Result<Outputs, TickError> {
        let out = self.runner.tick();
        self.inputs.borrow_mut().push(*self.runner.last_inputs());
        Ok(out)
    }

    fn command(&mut self, command: tst_controller::Telecommand) {
        self.runner.command(command);
    }
}

/// The controller inputs of the whole scenario of record, tick by tick.
fn recorded_inputs(s: &Scenario) -> Vec<Inputs> {
    let inputs = Rc::new(RefCell::new(Vec::new()));
    let rec = inputs.clone();
    let sim = Simulation::with_flight_computer(s, OPTIONS, move |devices| {
        let runner = runner(s, devices, true).map_err(SimError::ControllerConfig)?;
        Ok(Some(Box::new(Recorder {
            runner,
            inputs: rec,
        }) as Box<dyn FlightComputer>))
    });
    let run = sim.and_then(|sim| sim.run(|_, _| {}));
    if let Err(e) = run {
        panic!("{e}");
    }
    let v = inputs.borrow().clone();
    v
}

fn bench_model(c: &mut Criterion) {
    let s = scenario();
    let (mut model, y, t) = warm_state(&s, 30.0);
    let mut g = c.benchmark_group("model");
    g.bench_function("rhs", |b| b.iter(|| model.rhs(black_box(t), black_box(&y))));

    let h = s.tick_s() / f64::from(s.file.integrator.substeps);
    let mut rk4 = Rk4 { max_step_s: h };
    g.bench_function("rk4_step", |b| {
        b.iter(|| {
            let mut y1 = black_box(y);
            match rk4.advance(&mut model, t, &mut y1, t + h) {
                Ok(st) => (st, y1),
                Err(e) => panic!("{e}"),
            }
        })
    });

    // one adaptive step of the size the controller settles on (the scenario's tolerances)
    let i = &s.file.integrator;
    let mut dp = DormandPrince::new(AdaptiveConfig {
        rtol: i.rtol,
        atol: i.atol,
        max_step_s: i.tick_s,
        ..AdaptiveConfig::default()
    });
    let mut yw = y;
    if let Err(e) = dp.advance(&mut model, t, &mut yw, t + 1.0) {
        panic!("{e}");
    }
    // the step the controller settled on, halved until it is accepted at this state
    let mut h_dp = dp.step_size();
    let mut dp0 = dp.clone();
    loop {
        dp0.config.max_step_s = h_dp;
        let (mut d, mut yy) = (dp0.clone(), y);
        match d.advance(&mut model, t, &mut yy, t + h_dp) {
            Ok(st) if st.steps == 1 && st.rejected == 0 => break,
            Ok(_) => h_dp *= 0.5,
            Err(e) => panic!("{e}"),
        }
    }
    g.bench_function("adaptive_step", |b| {
        b.iter_batched(
            || (dp0.clone(), y),
            |(mut d, mut y1)| match d.advance(&mut model, t, &mut y1, t + h_dp) {
                Ok(st) => (st, y1),
                Err(e) => panic!("{e}"),
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn bench_controller(c: &mut Criterion) {
    let s = scenario();
    let inputs = recorded_inputs(&s);
    let ctl0 = match Controller::new(controller_config(&s, true)) {
        Ok(c) => c,
        Err(e) => panic!("{}: {}", e.field, e.reason),
    };
    let mut g = c.benchmark_group("controller");
    // the whole run's inputs through a fresh controller: the time per element is the
    // mean `step` over every mode the scenario of record visits
    g.throughput(Throughput::Elements(inputs.len() as u64));
    g.bench_function("step_900s_mean", |b| {
        b.iter_batched(
            || ctl0.clone(),
            |mut ctl| {
                for inp in &inputs {
                    black_box(ctl.step(black_box(inp)));
                }
                ctl
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn bench_scenario(c: &mut Criterion) {
    let s = scenario();
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    // simulated seconds per iteration: criterion's "elem/s" is the real-time factor
    g.throughput(Throughput::Elements(s.file.duration_s as u64));
    g.bench_function("detumble_900s_offset_reel", |b| {
        b.iter(|| {
            let run = Simulation::new(&s, OPTIONS).and_then(|sim| sim.run(|_, _| {}));
            match run {
                Ok(r) => r.summary.stabilized,
                Err(e) => panic!("{e}"),
            }
        })
    });
    g.finish();
}

fn bench_campaign(c: &mut Criterion) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/tumbling.toml");
    let s = match Scenario::load(&p) {
        Ok(s) => s,
        Err(e) => panic!("{}: {e}", p.display()),
    };
    let out = std::env::temp_dir().join(format!("tst-bench-campaign-{}", std::process::id()));
    let runs = 4;
    let campaign = Campaign {
        scenario: s,
        policy: Policy::OffsetReel,
        runs,
        seed: 5,
        jobs: Some(1),
        shard: None,
        out: out.clone(),
        plots: false,
    };
    let mut g = c.benchmark_group("campaign");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(15));
    // runs per iteration: criterion's "elem/s" is runs per second on one thread
    g.throughput(Throughput::Elements(runs));
    g.bench_function("tumbling_4_runs_1_thread", |b| {
        b.iter(|| match run_campaign(&campaign, &()) {
            Ok(r) => r.len(),
            Err(e) => panic!("{e}"),
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(out);
}

criterion_group!(
    benches,
    bench_model,
    bench_controller,
    bench_scenario,
    bench_campaign
);
criterion_main!(benches);
