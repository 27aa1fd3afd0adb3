//! Recorded closed-loop runs: the real controller against the simulator, so that a fuzz
//! case can start from a controller deep in Check, Detumble or Stable and perturb the
//! inputs it would really have seen.

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::OnceLock;

use tst_controller::{Config, Controller, Inputs, Outputs};
use tst_sim::flight::{controller_config, runner, FlightComputer, SimRunner};
use tst_sim::scenario::Scenario;
use tst_sim::sim::{Policy, RunOptions, SimError, Simulation};

/// A controller state to start from.
#[derive(Debug, Clone)]
pub struct Snap {
    /// index in [`Track::inputs`] of the next input
    pub next: usize,
    /// the controller after `next` ticks
    pub controller: Controller,
    /// its last outputs (zero before the first tick)
    pub prev: Outputs,
}

/// One recorded run.
#[derive(Debug, Clone)]
pub struct Track {
    /// the controller configuration of the run
    pub config: Config,
    /// the inputs of every tick
    pub inputs: Vec<Inputs>,
    /// states to start from (the first is a new controller)
    pub snaps: Vec<Snap>,
}

struct Log {
    inputs: Vec<Inputs>,
    snaps: Vec<Snap>,
}

struct Recorder {
    runner: SimRunner,
    log: Rc<RefCell<Log>>,
    snap_ticks: &'static [usize],
}

impl FlightComputer for Recorder {
    fn tick(&mut self) -> Result<Outputs, String> {
        let out = self.runner.tick();
        let mut log = self.log.borrow_mut();
        log.inputs.push(*self.runner.last_inputs());
        let k = log.inputs.len();
        if self.snap_ticks.contains(&k) {
            log.snaps.push(Snap {
                next: k,
                controller: self.runner.controller().clone(),
                prev: out,
            });
        }
        Ok(out)
    }
}

/// Ticks after which a snapshot is taken: Standby/Check, Check, early Detumble, late
/// Detumble, Stable (for the scenario of record).
pub const SNAP_TICKS: [usize; 5] = [3, 40, 200, 600, 1400];
/// Ticks recorded per run.
pub const TRACK_TICKS: usize = 1500;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Record `ticks` ticks of `name` under `policy`.
pub fn record(name: &str, policy: Policy, seed: u64, ticks: usize) -> Track {
    let s = scenario(name);
    let offset = policy == Policy::OffsetReel;
    let config = controller_config(&s, offset);
    let log = Rc::new(RefCell::new(Log {
        inputs: Vec::new(),
        snaps: Vec::new(),
    }));
    let l2 = log.clone();
    let mut sim = Simulation::with_flight_computer(&s, RunOptions { seed, policy }, |d| {
        let r = runner(&s, d, offset).map_err(SimError::ControllerConfig)?;
        Ok(Some(Box::new(Recorder {
            runner: r,
            log: l2,
            snap_ticks: &SNAP_TICKS,
        }) as Box<dyn FlightComputer>))
    })
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    for _ in 0..ticks {
        if sim.finished() {
            break;
        }
        sim.step().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    drop(sim);
    let log = Rc::try_unwrap(log)
        .map(RefCell::into_inner)
        .unwrap_or_else(|_| panic!("recorder still shared"));
    let fresh = Controller::new(config).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut snaps = vec![Snap {
        next: 0,
        controller: fresh,
        prev: Outputs::default(),
    }];
    snaps.extend(log.snaps);
    Track {
        config,
        inputs: log.inputs,
        snaps,
    }
}

/// The recorded runs, made once per process: the scenario of record with offset and reel,
/// the tumbling case reel-only.
pub fn tracks() -> &'static [Track] {
    static TRACKS: OnceLock<Vec<Track>> = OnceLock::new();
    TRACKS.get_or_init(|| {
        vec![
            record("detumble.toml", Policy::OffsetReel, 1, TRACK_TICKS),
            record("tumbling.toml", Policy::ReelOnly, 2, TRACK_TICKS),
        ]
    })
}
