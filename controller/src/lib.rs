//! Flight controller for the tethered space-tug (`SPEC.md` §4).
//!
//! `no_std`, heap-free, `f32`. The core is [`Controller::step`]: plain [`Inputs`] in,
//! [`Outputs`] out, deterministic, never panics, every command finite and inside the
//! actuator limits. [`Runner`] does the HAL I/O around it.
//!
//! The tick is a chain of stages passing plain data, each owning its state and its own
//! parameters (parsed once from [`Config`] by [`Params::new`]), in the order of
//! `docs/architecture.md` §3: 1 [`time`] (time base) → 2 [`gate`] (sensor gate) →
//! 3 [`estimator`] (MEKF for debris attitude and rate) → 4 [`measures`] → 5 [`tracking`]
//! (the actuators against their models) → 6 [`supervisor`] (modes and faults) →
//! 7 [`precheck`](mod@precheck) (the capability estimate) → 8 [`offset_law`] →
//! 9 [`reel_law`] → 10 [`telemetry`]. [`runner`] does the I/O.
//!
//! # Layers
//!
//! Modules import one way, from the bottom up (no file imports a file of a layer above
//! it, nor a later stage; `testkit/tests/flight_module_graph.rs` fails on any cycle):
//!
//! 1. `math` (the numeric helpers), [`types`] (the inputs, [`Mode`], [`FaultFlags`]) and
//!    [`config`] (the serde [`Config`] and its field rules): import nothing of the crate;
//! 2. [`plant`]: the plant quantities several stages share ([`Plant`]);
//! 3. [`stages`]: the stages 1–6, 8 and 9, each importing only the stages before it;
//! 4. [`precheck`](mod@precheck) (stage 7: its parameters, the formula, the reel-loop
//!    model) and [`telemetry`] (stage 10, with [`Telemetry`] and [`Outputs`]);
//! 5. [`params`] ([`Params`], the configuration parsed once) and the [`Controller`];
//! 6. [`runner`] (the HAL I/O around the controller).
//!
//! Design and derivations: `docs/controller.md`, `docs/precheck.md`.
//!
//! # One tick at a time
//!
//! [`Controller::step`] with the configuration of the scenario of record, fed at 10 Hz with
//! the samples of a debris at rest on a taut 50 m tether, aligned with it (identity
//! attitudes, the debris 52.2 m behind the tug along `−x` of `B1`, the tension near its
//! towing value with a little sensor noise, pose solutions at 5 Hz):
//!
//! ```
//! use tst_controller::{Config, Controller, Inputs, Mode};
//! use tst_hal::{
//!     OffsetReading, RelativePoseSample, TensionSample, TetherDirectionSample,
//!     TugAttitudeSample, WinchReading,
//! };
//!
//! let config = Config::scenario_of_record();
//! let inputs = |k: u64| {
//!     let t_us = k * 100_000;
//!     let pose_t_us = k / 2 * 200_000; // the latest pose solution
//!     Inputs {
//!         t_us,
//!         tug: TugAttitudeSample { t_us, q_nb1: [1.0, 0.0, 0.0, 0.0], valid: true, ..Default::default() },
//!         pose: RelativePoseSample {
//!             t_us: pose_t_us,
//!             q_b1b2: [1.0, 0.0, 0.0, 0.0],
//!             r_b1_m: [-52.2, 0.0, 0.0],
//!             valid: true,
//!         },
//!         tension: TensionSample { t_us, tension_n: 13.3 + 0.05 * (k as f32).sin(), valid: true },
//!         direction: TetherDirectionSample { t_us, u_b1: [-1.0, 0.0, 0.0], valid: true },
//!         winch: WinchReading { t_us, length_m: 50.0, ..Default::default() },
//!         offset: OffsetReading { t_us, ..Default::default() },
//!         offset_travel_m: Some(config.offset_travel_m),
//!         ..Default::default()
//!     }
//! };
//!
//! let mut controller = Controller::new(config)?;
//! let outputs: Vec<_> = (0..300).map(|k| controller.step(&inputs(k))).collect();
//! let first = |mode: Mode| outputs.iter().position(|o| o.mode == mode);
//! // Standby until the estimator has two pose samples, Check while it converges, the
//! // pre-check on entering Detumble (on the next tick when that one had a pose update:
//! // the two never share a tick's budget), then Stable: there is nothing to damp
//! assert_eq!(outputs[0].mode, Mode::Standby);
//! let (check, detumble) = (first(Mode::Check).unwrap(), first(Mode::Detumble).unwrap());
//! let stable = first(Mode::Stable).unwrap();
//! assert!(check <= 5 && check < detumble && detumble < stable && stable < 300);
//! let precheck = outputs[detumble + 1].telemetry.precheck;
//! assert!(precheck.computed && precheck.capturable);
//! for o in &outputs {
//!     assert!(!o.telemetry.faults.any());
//!     assert!(o.reel_rate_cmd_m_s.abs() <= config.winch_max_rate_m_s);
//!     assert!(o.offset_cmd_u_m.abs() <= config.offset_travel_m);
//!     assert!(o.offset_cmd_v_m.abs() <= config.offset_travel_m);
//! }
//! assert!((outputs[299].telemetry.tension_filtered_n - 13.3).abs() < 0.1);
//!
//! // the load cell stops vouching for its samples: `tension_stale`, then Safe
//! let safe = (300..400)
//!     .map(|k| {
//!         let mut i = inputs(k);
//!         i.tension.valid = false;
//!         (k, controller.step(&i))
//!     })
//!     .find(|(_, o)| o.mode == Mode::Safe)
//!     .unwrap();
//! assert!(safe.1.telemetry.faults.tension_stale);
//! assert!((safe.0 - 300) as f32 * config.tick_s <= config.tension_timeout_s + 0.2);
//! assert_eq!(safe.1.offset_cmd_u_m, 0.0);
//! # Ok::<(), tst_controller::ConfigError>(())
//! ```
#![no_std]
#![deny(missing_docs, unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

// layer 1: imports nothing of the crate
pub mod config;
mod math;
pub mod types;
// layer 2
pub mod plant;
// layer 3: the stages, in tick order
pub mod stages;
// layer 4
pub mod precheck;
pub mod telemetry;
// layer 5
mod controller;
pub mod params;
// layer 6
pub mod runner;

pub use stages::estimator::inertia_id;
pub use stages::{estimator, gate, measures, offset_law, reel_law, supervisor, time, tracking};

pub use config::{Config, ConfigError};
pub use controller::{law_modes, Controller, DebrisTruth};
pub use estimator::{
    Estimate, Estimator, EstimatorParams, IntegrityLoss, PoseOutcome, TorqueModel,
};
pub use gate::{GateParams, Sensed, SensorGate};
pub use inertia_id::{InertiaId, InertiaIdParams};
pub use measures::EstimatedMeasures;
pub use offset_law::{OffsetCommand, OffsetLaw, OffsetLawMode, OffsetParams};
pub use params::{Params, TakeUpParams};
pub use plant::{Anchor, DebrisInertia, Plant};
pub use precheck::{
    precheck, precheck_approaching, Precheck, PrecheckLimit, PrecheckParams, PrecheckReport,
    NEVER_S,
};
pub use reel_law::{ReelCommand, ReelInputs, ReelLaw, ReelParams, ReelTerms};
pub use runner::{Parts, Runner, RunnerDevices};
pub use supervisor::{EstimateStatus, Health, Supervisor, SupervisorParams};
pub use telemetry::{Outputs, Telemetry};
pub use time::{Tick, TimeBase, TimeParams};
pub use tracking::{ActuatorMonitor, Tracking, TrackingParams};
pub use tst_hal::FieldError;
pub use types::{
    CommandAck, CommandRefusal, FaultFlags, Inputs, Mode, ReadErrors, Telecommand, WriteErrors,
    WriteReport, PRECHECK_BUDGET_RANGE_S,
};
