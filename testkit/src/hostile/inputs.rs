//! Hostile controller inputs, shared by the controller property test
//! (`tests/tests/prop_controller.rs`) and its fuzz target (`fuzz/src/controller.rs`):
//! recorded closed-loop runs to start from (the real controller against the simulator, so
//! a case can begin deep in Check, Detumble or Stable with the inputs it would really have
//! seen) and the corruptions applied to those inputs.
//!
//! A corruption may be sustained: the same clock op and corruption repeated over many ticks
//! (a frozen clock for seconds, then running on from the frozen value; a pose stream that
//! lags for seconds; writes that keep failing; an offset stage that stays not homed).

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::OnceLock;

use tst_controller::{Config, Controller, Inputs, Outputs, WriteErrors};
use tst_sim::flight::{controller_config, runner, FlightComputer, Policy, SimRunner, TickError};
use tst_sim::sim::{RunOptions, SimError, Simulation};

/// [µs] control period of the recorded runs
pub const TICK_US: u64 = 100_000;
/// Ticks after which a snapshot is taken: Standby/Check, Check, early Detumble, late
/// Detumble, Stable (for the scenario of record).
pub const SNAP_TICKS: [usize; 5] = [3, 40, 200, 600, 1400];
/// Ticks recorded per run.
pub const TRACK_TICKS: usize = 1500;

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

impl Track {
    /// [µs] the clock just before the input `snap.next`.
    pub fn time_before(&self, snap: &Snap) -> u64 {
        snap.next
            .checked_sub(1)
            .and_then(|k| self.inputs.get(k))
            .map_or(0, |i| i.t_us)
    }

    /// The recorded input at `idx` (the last one repeated past the end), its timestamps
    /// moved onto `now`.
    pub fn base(&self, idx: usize, now: u64) -> Inputs {
        let mut i = self
            .inputs
            .get(idx.min(self.inputs.len().saturating_sub(1)))
            .copied()
            .unwrap_or_default();
        let by = i128::from(now) - i128::from(i.t_us);
        i.t_us = now;
        for t in [
            &mut i.tug.t_us,
            &mut i.pose.t_us,
            &mut i.tension.t_us,
            &mut i.direction.t_us,
            &mut i.winch.t_us,
            &mut i.offset.t_us,
        ] {
            *t = (i128::from(*t) + by).clamp(0, i128::from(u64::MAX)) as u64;
        }
        i
    }

    /// The recorded input at `idx` on a tick at `now` (as [`Track::base`]), corrupted by
    /// `c`. A pose lag ([`Corruption::pose_lag_us`]) delivers the pose sample recorded
    /// that long before (to the tick), its timestamp that much older: a stream that keeps
    /// its cadence and content, only late.
    pub fn corrupted(&self, idx: usize, now: u64, c: &Corruption) -> Inputs {
        let mut i = self.base(idx, now);
        if let Some(lag) = c.pose_lag_us {
            let lag = u64::from(lag);
            let back = usize::try_from(lag / TICK_US).unwrap_or(usize::MAX);
            let mut old = self.base(idx.saturating_sub(back), now).pose;
            // `base` put tick `idx − back` at `now`: move it back by the whole lag (the
            // ticks it stands for and the rest of a tick)
            old.t_us = old.t_us.saturating_sub(lag);
            i.pose = old;
        }
        c.apply(&mut i, now);
        i
    }
}

#[derive(Default)]
struct Log {
    inputs: Vec<Inputs>,
    snaps: Vec<Snap>,
}

struct Recorder {
    runner: SimRunner,
    log: Rc<RefCell<Log>>,
}

impl FlightComputer for Recorder {
    fn tick(&mut self) -> Result<Outputs, TickError> {
        let out = self.runner.tick();
        let mut log = self.log.borrow_mut();
        log.inputs.push(*self.runner.last_inputs());
        let k = log.inputs.len();
        if SNAP_TICKS.contains(&k) {
            log.snaps.push(Snap {
                next: k,
                controller: self.runner.controller().clone(),
                prev: out,
            });
        }
        Ok(out)
    }

    fn command(&mut self, command: tst_controller::Telecommand) {
        self.runner.command(command);
    }
}

/// Record `ticks` ticks of the shipped scenario `name` under `policy` (panics when the
/// shipped scenario does not run: these are test fixtures).
pub fn record(name: &str, policy: Policy, seed: u64, ticks: usize) -> Track {
    let s = crate::scenarios::load(name);
    let offset = policy == Policy::OffsetReel;
    let config = controller_config(&s, offset);
    let log = Rc::new(RefCell::new(Log::default()));
    let l2 = log.clone();
    let mut sim = Simulation::with_flight_computer(&s, RunOptions { seed, policy }, |d| {
        let runner = runner(&s, d, offset).map_err(SimError::ControllerConfig)?;
        Ok(Some(
            Box::new(Recorder { runner, log: l2 }) as Box<dyn FlightComputer>
        ))
    })
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    for _ in 0..ticks {
        if sim.finished() {
            break;
        }
        sim.step().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    drop(sim);
    let log = log.take();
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

/// How the clock moves on a corrupted tick.
#[derive(Debug, Clone, PartialEq)]
pub enum Clock {
    /// one period on
    Next,
    /// the same time again
    Same,
    /// back by this many µs
    Back(u32),
    /// forward by this many µs
    Forward(u32),
    /// any time at all
    Raw(u64),
}

impl Clock {
    /// [µs] the clock after `now`.
    pub fn after(&self, now: u64) -> u64 {
        match *self {
            Clock::Next => now.saturating_add(TICK_US),
            Clock::Same => now,
            Clock::Back(d) => now.saturating_sub(u64::from(d)),
            Clock::Forward(d) => now.saturating_add(u64::from(d)),
            Clock::Raw(x) => x,
        }
    }
}

/// Special values a corrupted field may take.
pub const SPECIAL: [f32; 16] = [
    f32::NAN,
    -f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    0.0,
    -0.0,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1.0e-40,
    1.0e30,
    -1.0e30,
    1.0e5,
    -1.0e5,
    1.0,
    -1.0,
];

/// What a corrupted field becomes.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `SPECIAL[k]` (index wraps)
    Special(usize),
    /// an arbitrary bit pattern
    Bits(u32),
    /// the recorded value moved by `d`% of (its magnitude + 1)
    Near(i8),
    /// the recorded value times `s/16`
    Scale(i8),
}

impl Value {
    /// The corrupted value of a field whose recorded value is `base`.
    pub fn of(&self, base: f32) -> f32 {
        match *self {
            Value::Special(k) => SPECIAL[k % SPECIAL.len()],
            Value::Bits(b) => f32::from_bits(b),
            Value::Near(d) => base + f32::from(d) * 1.0e-2 * (base.abs() + 1.0),
            Value::Scale(s) => base * f32::from(s) / 16.0,
        }
    }
}

/// What a corrupted sample timestamp becomes.
#[derive(Debug, Clone, PartialEq)]
pub enum Stamp {
    /// 0
    Zero,
    /// `u64::MAX`
    Max,
    /// any value
    Raw(u64),
    /// this many µs before the tick
    Past(u32),
    /// this many µs after the tick
    Future(u32),
}

impl Stamp {
    /// [µs] the timestamp on a tick at `now`.
    pub fn at(&self, now: u64) -> u64 {
        match *self {
            Stamp::Zero => 0,
            Stamp::Max => u64::MAX,
            Stamp::Raw(x) => x,
            Stamp::Past(d) => now.saturating_sub(u64::from(d)),
            Stamp::Future(d) => now.saturating_add(u64::from(d)),
        }
    }
}

/// Number of corruptible scalar fields, see [`field`].
pub const N_FIELDS: u8 = 25;

/// The `k`-th corruptible scalar of `i` (`k` wraps at [`N_FIELDS`]).
pub fn field(i: &mut Inputs, k: u8) -> &mut f32 {
    let k = usize::from(k % N_FIELDS);
    match k {
        0..=3 => &mut i.tug.q_nb1[k],
        4..=6 => &mut i.tug.omega_b1_rad_s[k - 4],
        7..=9 => &mut i.tug.omega_on_n_rad_s[k - 7],
        10..=13 => &mut i.pose.q_b1b2[k - 10],
        14..=16 => &mut i.pose.r_b1_m[k - 14],
        17 => &mut i.tension.tension_n,
        18..=20 => &mut i.direction.u_b1[k - 18],
        21 => &mut i.winch.length_m,
        22 => &mut i.winch.rate_m_s,
        23 => &mut i.offset.u_m,
        _ => &mut i.offset.v_m,
    }
}

/// The `k`-th sample timestamp of `i` (`k` wraps at 6).
pub fn stamp(i: &mut Inputs, k: u8) -> &mut u64 {
    match k % 6 {
        0 => &mut i.tug.t_us,
        1 => &mut i.pose.t_us,
        2 => &mut i.tension.t_us,
        3 => &mut i.direction.t_us,
        4 => &mut i.winch.t_us,
        _ => &mut i.offset.t_us,
    }
}

/// The corruption of one tick's inputs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Corruption {
    /// device read errors, one bit per device (clock, tug, pose, tension, direction, winch,
    /// offset)
    pub read_errors: u8,
    /// flags toggled, one bit each: validity of tug, pose, tension, direction; winch
    /// stalled, runaway, min stop, max stop, driver fault; offset u stuck, v stuck, not
    /// homed
    pub flags: u16,
    /// fields replaced (index for [`field`], new value)
    pub values: Vec<(u8, Value)>,
    /// timestamps replaced (index for [`stamp`], new stamp)
    pub stamps: Vec<(u8, Stamp)>,
    /// the previous tick's write errors, as reported in [`Inputs::last_write`], replaced
    /// (each device's error, or none)
    pub write_errors: Option<WriteErrors>,
    /// the previous tick's held-command report corrupted
    pub held: Option<Held>,
    /// [µs] the pose stream lags by this much (applied by [`Track::corrupted`]: the sample
    /// of that long ago, its timestamp that much older)
    pub pose_lag_us: Option<u32>,
    /// an operator's telecommand sent with the tick (issue 20), allowed or not
    pub command: Option<tst_controller::Telecommand>,
}

/// The telecommand `sel` picks (wrapping at 7): each kind, and `SetPrecheckBudget` both
/// with the raw bits `bits` as its budget (NaN, infinities, subnormals, out of range) and
/// with a budget inside the allowed range.
pub fn telecommand(sel: u8, bits: u32) -> tst_controller::Telecommand {
    use tst_controller::Telecommand as T;
    match sel % 7 {
        0 => T::ClearSafeLatch,
        1 => T::AbortToSafe,
        2 => T::HoldStandby,
        3 => T::ArmDetumble,
        6 => T::EndOfBurn,
        4 => T::SetPrecheckBudget {
            budget_s: f32::from_bits(bits),
        },
        _ => T::SetPrecheckBudget {
            budget_s: 1.0 + (bits % 3600) as f32,
        },
    }
}

/// A corrupted held-command report ([`tst_controller::WriteReport`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Held {
    /// toggle `held_known`
    pub toggle_known: bool,
    /// held commands replaced (index for [`held_value`], new value)
    pub values: Vec<(u8, Value)>,
}

/// Number of corruptible held commands, see [`held_value`].
pub const N_HELD: u8 = 3;

/// The `k`-th held command of `i`'s write report (`k` wraps at [`N_HELD`]): reel rate,
/// offset u, offset v.
pub fn held_value(i: &mut Inputs, k: u8) -> &mut f32 {
    let w = &mut i.last_write;
    match k % N_HELD {
        0 => &mut w.reel_rate_m_s,
        1 => &mut w.offset_u_m,
        _ => &mut w.offset_v_m,
    }
}

/// [µs] the shortest and the longest extra pose lag worth trying: from one tick to three
/// times the controller's limit (`tst_controller::estimator::MAX_POSE_LAG_S`, 1 s), as long
/// as the 3 s after which `pose_rejected` is raised.
pub const POSE_LAG_US: (u32, u32) = (100_000, 3_000_000);

impl Corruption {
    /// Corrupt `i`, the inputs of a tick at `now`.
    pub fn apply(&self, i: &mut Inputs, now: u64) {
        let e = self.read_errors;
        let r = &mut i.read_errors;
        let failed = |bit: u8| (e & bit != 0).then_some(tst_hal::ErrorKind::Comm);
        r.clock = failed(1);
        r.tug = failed(2);
        r.pose = failed(4);
        r.tension = failed(8);
        r.direction = failed(16);
        r.winch = failed(32);
        r.offset = failed(64);
        let bit = |k: u32| self.flags & (1 << k) != 0;
        i.tug.valid ^= bit(0);
        i.pose.valid ^= bit(1);
        i.tension.valid ^= bit(2);
        i.direction.valid ^= bit(3);
        let w = &mut i.winch.faults;
        w.stalled ^= bit(4);
        w.runaway ^= bit(5);
        w.at_min_stop ^= bit(6);
        w.at_max_stop ^= bit(7);
        w.driver_fault ^= bit(8);
        let o = &mut i.offset.faults;
        o.u_stuck ^= bit(9);
        o.v_stuck ^= bit(10);
        o.not_homed ^= bit(11);
        for (k, v) in &self.values {
            let x = field(i, *k);
            *x = v.of(*x);
        }
        for (k, s) in &self.stamps {
            *stamp(i, *k) = s.at(now);
        }
        if let Some(e) = self.write_errors {
            i.last_write.errors = e;
        }
        if let Some(h) = &self.held {
            i.last_write.held_known ^= h.toggle_known;
            for (k, v) in &h.values {
                let x = held_value(i, *k);
                *x = v.of(*x);
            }
        }
        if self.command.is_some() {
            i.command = self.command;
        }
    }
}
