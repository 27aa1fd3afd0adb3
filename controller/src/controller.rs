//! The controller core: one pure, deterministic `step(&Inputs) -> Outputs` per tick, as a
//! chain of stages that pass plain data, in the order of `docs/architecture.md` §3:
//!
//! 1 time base → 2 sensor gate → 3 estimator → 4 measures → 5 actuator tracking →
//! 6 supervisor → 7 pre-check → 8 offset law → 9 reel law → 10 telemetry.
//!
//! Each stage owns its state and its parameters (parsed once, [`Params::new`]); what one
//! stage hands the next is a plain struct.

use crate::config::{Config, ConfigError};
use crate::math::{quat, vec3};
use crate::params::{Params, TakeUpParams};
use crate::precheck::Precheck;
use crate::stages::estimator::{Estimate, Estimator};
use crate::stages::gate::{Sensed, SensorGate};
use crate::stages::measures::EstimatedMeasures;
use crate::stages::offset_law::{OffsetLaw, OffsetLawMode};
use crate::stages::reel_law::{ReelInputs, ReelLaw};
use crate::stages::supervisor::{EstimateStatus, Health, Supervisor};
use crate::stages::time::TimeBase;
use crate::stages::tracking::ActuatorMonitor;
use crate::telemetry::{record, Outputs, SupervisorReport, TickData};
use crate::types::{CommandAck, Inputs, Mode, Telecommand};

/// The true debris attitude and rate, for the oracle [`Controller::step_with_truth`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DebrisTruth {
    /// [-] true `q_NB2`, scalar first
    pub q_nb2: [f32; 4],
    /// [rad/s] true inertial body rate in `B2`
    pub omega_b2_rad_s: [f32; 3],
}

impl DebrisTruth {
    /// Put the truth into `estimate` as a converged, exact one (non-finite truth is ignored).
    fn replace(&self, estimate: &mut Estimate) {
        if let (Some(q), Some(w)) = (quat(self.q_nb2), vec3(self.omega_b2_rad_s)) {
            estimate.q_nb2 = q;
            estimate.omega_b2_rad_s = w;
            estimate.initialised = true;
            estimate.converged = true;
            estimate.within_thresholds = true;
            estimate.attitude_sigma_rad = 0.0;
            estimate.rate_sigma_rad_s = 0.0;
        }
    }
}

/// The flight controller: the tick's stages, each with its own parameters and state.
#[derive(Debug, Clone)]
pub struct Controller {
    time: TimeBase,
    gate: SensorGate,
    estimator: Estimator,
    supervisor: Supervisor,
    precheck: Precheck,
    offset_law: OffsetLaw,
    reel_law: ReelLaw,
    monitor: ActuatorMonitor,
    /// the controller's own parameters: Safe's take-up of a confirmed slack
    take_up: TakeUpParams,
}

impl Controller {
    /// A controller for a configuration, which is validated and parsed first.
    ///
    /// ```
    /// use tst_controller::{Config, ConfigError, Controller, Inputs, Mode};
    /// let mut c = Controller::new(Config::scenario_of_record())?;
    /// let out = c.step(&Inputs::default());
    /// assert_eq!(out.mode, Mode::Standby);
    /// assert_eq!(out.reel_rate_cmd_m_s, 0.0);
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub fn new(config: Config) -> Result<Controller, ConfigError> {
        let p = Params::new(&config)?;
        Ok(Controller {
            time: TimeBase::new(p.time()),
            gate: SensorGate::new(p.gate()),
            estimator: Estimator::new(p.estimator()),
            supervisor: Supervisor::new(p.supervisor()),
            precheck: Precheck::new(p.precheck()),
            offset_law: OffsetLaw::new(p.offset()),
            reel_law: ReelLaw::new(p.reel()),
            monitor: ActuatorMonitor::new(p.tracking()),
            take_up: TakeUpParams::of(&config),
        })
    }

    /// Back to the state right after [`Controller::new`].
    pub fn reset(&mut self) {
        self.time.reset();
        self.gate.reset();
        self.estimator.reset();
        self.supervisor.reset();
        self.precheck.reset();
        self.offset_law.reset();
        self.reel_law.reset();
        self.monitor.reset();
    }

    /// The estimator (read-only, for tests and telemetry).
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// Advance one tick.
    pub fn step(&mut self, inputs: &Inputs) -> Outputs {
        self.step_with_truth(inputs, None)
    }

    /// Advance one tick, with the debris state of the estimate replaced by `truth` when
    /// given: the oracle the simulator's `offset-reel-truth` policy runs, so a comparison
    /// shows what estimation costs. The estimator still runs and keeps its own state; every
    /// later stage, and the telemetry's estimate fields, see the truth instead (so the
    /// oracle also leaves Check at once: it is converged from the first tick). Never used
    /// in flight.
    pub fn step_with_truth(&mut self, inputs: &Inputs, truth: Option<&DebrisTruth>) -> Outputs {
        let tick = self.time.update(inputs.t_us, inputs.read_errors.clock);
        let command = inputs.command.map(|c| self.command(c));
        let sensed = self.gate.update(inputs, &tick, self.offset_law.command_m());
        let mut estimate = self.estimator.tick(tick.dt_s, &sensed);
        if let Some(t) = truth {
            t.replace(&mut estimate);
        }
        let measured = EstimatedMeasures::of(&estimate, &sensed);
        let tracking = self.monitor.update(tick.dt_s, &inputs.last_write, &sensed);
        // the verdict of the pre-check made for this detumble (last tick's report)
        self.supervisor
            .set_tether_refused(self.precheck.refuses_detumble());
        let slack_seen_m = self.slack_seen_by_pose(&sensed);
        let mode = self.supervisor.update(
            &Health::of(&tick, &sensed, &tracking, slack_seen_m > 0.0),
            &EstimateStatus::of(&estimate, &measured),
        );
        // this tick's new pose sample, as the bodies' separation
        let pose_sample = sensed
            .pose
            .as_ref()
            .filter(|f| f.is_new)
            .map(|f| (f.t_us, f.r_b1_m.norm()));
        let precheck = self.precheck.update(
            self.supervisor.precheck_due(),
            estimate.pose_used,
            mode,
            &measured,
            sensed.tension_n,
            pose_sample,
        );
        let (offset_mode, reel_mode) = law_modes(mode, estimate.converged);
        let offset = self.offset_law.update(
            offset_mode,
            self.supervisor.offset_degraded(),
            &measured,
            sensed.tension_n,
            &sensed.offset,
        );
        let reel = self.reel_law.update(&ReelInputs {
            mode: reel_mode,
            // the feed-forward of the estimated rotation follows the thresholds themselves
            // (it fades out while a σ is above them, as it always has)
            converged: estimate.within_thresholds,
            measured: &measured,
            p2_b2_m: sensed.p2_b2_m,
            tension_n: sensed.tension_n,
            winch: sensed.winch,
            stage_velocity_b2_m_s: offset.stage_velocity_b2_m_s,
            take_up_slack_m: if mode == Mode::Safe
                && self.take_up.enabled()
                && (self.supervisor.faults().tether_only() || self.supervisor.burn_ended())
            {
                slack_seen_m
            } else {
                0.0
            },
            pose: pose_sample,
        });
        self.monitor
            .commanded(reel.rate_m_s, (offset.u_m, offset.v_m));
        let mut telemetry = record(&TickData {
            tick: &tick,
            sensed: &sensed,
            estimate: &estimate,
            measured: &measured,
            tracking: &tracking,
            supervisor: SupervisorReport {
                mode_time_s: self.supervisor.mode_time_s(),
                faults: self.supervisor.faults(),
                check_overdue: self.supervisor.check_overdue(),
            },
            precheck: &precheck,
            offset: &offset,
            reel: &reel,
        });
        telemetry.command = command;
        Outputs {
            reel_rate_cmd_m_s: reel.rate_m_s,
            offset_cmd_u_m: offset.u_m,
            offset_cmd_v_m: offset.v_m,
            mode,
            telemetry,
        }
    }
}

impl Controller {
    /// Validate and act on an operator's telecommand; its acknowledgement.
    #[inline(never)] // rare (firmware flash)
    fn command(&mut self, command: Telecommand) -> CommandAck {
        let refused = self.supervisor.command(command);
        let command = match command {
            Telecommand::SetPrecheckBudget { budget_s } if refused.is_none() => {
                self.precheck.set_budget_s(budget_s);
                command
            }
            // echoed finite: telemetry carries no NaN
            Telecommand::SetPrecheckBudget { budget_s } if !budget_s.is_finite() => {
                Telecommand::SetPrecheckBudget { budget_s: 0.0 }
            }
            other => other,
        };
        CommandAck { command, refused }
    }

    /// [m] the slack the pose sensor confirms (0 when it does not): the deployed length
    /// minus the span from the tug's exit to the debris anchor, beyond
    /// [`SLACK_CONFIRM_SIGMAS`](crate::params::SLACK_CONFIRM_SIGMAS) σ of the pose position
    /// noise (after the burn, no more than the length above the take-up floor). A load cell that reads
    /// low on a taut tether must not make Safe reel in against it.
    #[inline(never)] // once per tick (firmware flash)
    fn slack_seen_by_pose(&self, sensed: &Sensed) -> f32 {
        match (&sensed.pose, &sensed.winch) {
            (Some(f), Some(w)) => {
                let a1 = self.take_up.tug_exit_a1_b1_m();
                let span_m = (a1 - f.r_b1_m - f.q_b1b2 * sensed.p2_b2_m).norm();
                let margin_m = self.take_up.margin_m();
                let mut slack_m = w.length_m - margin_m - span_m;
                if self.supervisor.burn_ended() {
                    // no further in than the floor: the slack inside it stays (the bodies'
                    // coast may turn inside it; a shorter line would snatch them together)
                    slack_m = slack_m.min(w.length_m - self.take_up.floor_m());
                }
                if slack_m.is_finite() {
                    slack_m.max(0.0)
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }
}

/// What each law is told to do in `mode`: the offset law's mode and the reel law's.
///
/// The offset law holds the anchor in Safe and Standby, re-centres it in Check and damps
/// in Detumble and Stable. Two cases differ from the supervisor's mode. Standby holds the
/// offset where it is, as Safe does: the reel is parked, so a moving anchor would change a span nothing follows
/// (the anchor is re-centred in Check, with the tension loop running). And in Detumble or
/// Stable the laws act only on a converged estimate: unconverged, both behave as in Check
/// (the offset re-centred within its limits, the reel a plain tension loop, no modulation).
pub fn law_modes(mode: Mode, converged: bool) -> (OffsetLawMode, Mode) {
    let reel = match mode {
        Mode::Detumble | Mode::Stable if !converged => Mode::Check,
        // keeping the tether taut is Check's reel work: tension loop, feed-forward
        Mode::Taut => Mode::Check,
        m => m,
    };
    let offset = match reel {
        Mode::Standby | Mode::Safe => OffsetLawMode::Hold,
        Mode::Check => OffsetLawMode::Recentre,
        Mode::Detumble | Mode::Stable => OffsetLawMode::Damp,
        Mode::Taut => OffsetLawMode::Recentre,
    };
    (offset, reel)
}
