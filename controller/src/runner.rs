//! Thin runner: reads every device through the `tst-hal` traits, steps the controller,
//! writes the commands. All decisions stay in [`Controller::step`].

use crate::controller::{Controller, DebrisTruth};
use crate::math::ClampTo;
use crate::telemetry::Outputs;
pub use crate::types::WriteErrors;
use crate::types::{Inputs, ReadErrors, Telecommand, WriteReport};
use tst_hal::{
    Clock, Error, ErrorKind, OffsetActuator, RelativePoseSensor, TensionSensor,
    TetherDirectionSensor, TugAttitudeSensor, Winch,
};

/// The devices a [`Runner`] drives: one per `tst-hal` trait (the simulator's own
/// simulated set is `tst_sim::devices::Devices`).
#[derive(Debug)]
pub struct RunnerDevices<C, A, P, T, D, W, O> {
    /// Monotonic clock.
    pub clock: C,
    /// Tug attitude (ADCS).
    pub tug: A,
    /// Relative-pose sensor.
    pub pose: P,
    /// Load cell.
    pub tension: T,
    /// Tether direction sensor.
    pub direction: D,
    /// Winch.
    pub winch: W,
    /// Offset actuator.
    pub offset: O,
}

impl<C, A, P, T, D, W, O> RunnerDevices<C, A, P, T, D, W, O>
where
    C: Clock,
    A: TugAttitudeSensor,
    P: RelativePoseSensor,
    T: TensionSensor,
    D: TetherDirectionSensor,
    W: Winch,
    O: OffsetActuator,
{
    /// Read every device into the controller's inputs. A failed read keeps the sample of
    /// `last` and records the driver's [`ErrorKind`] in `read_errors` (so does any host
    /// that ships the inputs to another processor: the same reads, in the same order).
    pub fn read_inputs(&mut self, last: &Inputs) -> Inputs {
        let mut inp = *last;
        inp.read_errors = ReadErrors {
            clock: take(self.clock.now_us(), &mut inp.t_us),
            tug: take(self.tug.read_attitude(), &mut inp.tug),
            pose: take(self.pose.read_pose(), &mut inp.pose),
            tension: take(self.tension.read_tension(), &mut inp.tension),
            direction: take(self.direction.read_direction(), &mut inp.direction),
            winch: take(self.winch.read(), &mut inp.winch),
            offset: take(self.offset.read(), &mut inp.offset),
        };
        inp.offset_travel_m = Some(self.offset.limits().travel_m);
        inp
    }

    /// Write the controller's commands. The controller already honours its configured
    /// limits; the devices' own readback limits are applied as well so that a mismatched
    /// configuration cannot cause an out-of-range rejection.
    pub fn write_commands(&mut self, out: &Outputs) -> WriteErrors {
        self.write(out, &WriteReport::default()).errors
    }

    /// Write the controller's commands (as [`RunnerDevices::write_commands`]) and report what
    /// became of them for the controller's next [`Inputs::last_write`]: which writes failed
    /// and the command each device now holds (the one written, within the device's own
    /// limits; the one of `held` where the write failed).
    pub fn write(&mut self, out: &Outputs, held: &WriteReport) -> WriteReport {
        let wl = self.winch.limits();
        let rate = clamp_sym(out.reel_rate_cmd_m_s, wl.max_rate_m_s);
        let ol = self.offset.limits();
        let u = clamp_sym(out.offset_cmd_u_m, ol.travel_m);
        let v = clamp_sym(out.offset_cmd_v_m, ol.travel_m);
        let errors = WriteErrors {
            winch: self.winch.command_rate(rate).err().map(|e| e.kind()),
            offset: self.offset.command_position(u, v).err().map(|e| e.kind()),
        };
        let (reel_rate_m_s, (offset_u_m, offset_v_m)) = (
            if errors.winch.is_some() {
                held.reel_rate_m_s
            } else {
                rate
            },
            if errors.offset.is_some() {
                (held.offset_u_m, held.offset_v_m)
            } else {
                (u, v)
            },
        );
        WriteReport {
            errors,
            held_known: true,
            reel_rate_m_s,
            offset_u_m,
            offset_v_m,
        }
    }
}

/// Store a successful read in `slot`; the error's kind otherwise (`slot` keeps its value).
fn take<T, E: Error>(read: Result<T, E>, slot: &mut T) -> Option<ErrorKind> {
    match read {
        Ok(v) => {
            *slot = v;
            None
        }
        Err(e) => Some(e.kind()),
    }
}

/// RunnerDevices and controller handed back by [`Runner::destroy`].
pub type Parts<C, A, P, T, D, W, O> = (RunnerDevices<C, A, P, T, D, W, O>, Controller);

/// Controller plus devices; one [`Runner::tick`] per control period.
#[derive(Debug)]
pub struct Runner<C, A, P, T, D, W, O> {
    devices: RunnerDevices<C, A, P, T, D, W, O>,
    controller: Controller,
    last: Inputs,
    last_write: WriteReport,
    write_error_count: u32,
    /// the telecommand the next tick carries
    command: Option<Telecommand>,
}

impl<C, A, P, T, D, W, O> Runner<C, A, P, T, D, W, O>
where
    C: Clock,
    A: TugAttitudeSensor,
    P: RelativePoseSensor,
    T: TensionSensor,
    D: TetherDirectionSensor,
    W: Winch,
    O: OffsetActuator,
{
    /// Wrap devices and a controller.
    pub fn new(devices: RunnerDevices<C, A, P, T, D, W, O>, controller: Controller) -> Self {
        Runner {
            devices,
            controller,
            last: Inputs::default(),
            last_write: WriteReport {
                held_known: true,
                ..WriteReport::default()
            },
            write_error_count: 0,
            command: None,
        }
    }

    /// Queue an operator's telecommand for the next tick (it replaces one not yet sent).
    pub fn command(&mut self, command: Telecommand) {
        self.command = Some(command);
    }

    /// Read all devices, step the controller, write the commands.
    ///
    /// A failed read keeps the previous sample and records its kind in `read_errors`; a
    /// failed write is recorded, with its kind, in [`Runner::write_errors`] and reaches the
    /// controller on the next tick, with the commands the devices hold
    /// ([`Inputs::last_write`]).
    pub fn tick(&mut self) -> Outputs {
        self.tick_with_truth(None)
    }

    /// One tick of the oracle: as [`Runner::tick`], with the debris state the laws see
    /// replaced by `truth` ([`Controller::step_with_truth`]; simulation only).
    pub fn tick_with_truth(&mut self, truth: Option<&DebrisTruth>) -> Outputs {
        let mut inp = self.devices.read_inputs(&self.last);
        inp.last_write = self.last_write;
        inp.command = self.command.take();
        self.last = inp;
        let out = self.controller.step_with_truth(&inp, truth);
        self.last_write = self.devices.write(&out, &self.last_write);
        if self.last_write.errors.any() {
            self.write_error_count = self.write_error_count.saturating_add(1);
        }
        out
    }

    /// The controller (read-only).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The controller (to reset it).
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// The inputs built on the last tick.
    pub fn last_inputs(&self) -> &Inputs {
        &self.last
    }

    /// Command writes that failed on the last tick.
    pub fn write_errors(&self) -> WriteErrors {
        self.last_write.errors
    }

    /// What became of the last tick's command writes (passed to the next tick).
    pub fn last_write(&self) -> WriteReport {
        self.last_write
    }

    /// [-] ticks on which at least one command write failed.
    pub fn write_error_count(&self) -> u32 {
        self.write_error_count
    }

    /// The devices (e.g. to inspect simulated hardware).
    pub fn devices(&self) -> &RunnerDevices<C, A, P, T, D, W, O> {
        &self.devices
    }

    /// The devices, mutable.
    pub fn devices_mut(&mut self) -> &mut RunnerDevices<C, A, P, T, D, W, O> {
        &mut self.devices
    }

    /// Give the devices and the controller back.
    pub fn destroy(self) -> Parts<C, A, P, T, D, W, O> {
        (self.devices, self.controller)
    }

    /// Same as [`Runner::destroy`].
    pub fn into_parts(self) -> Parts<C, A, P, T, D, W, O> {
        self.destroy()
    }
}

/// `x` within `±lim`; zero when either is unusable.
fn clamp_sym(x: f32, lim: f32) -> f32 {
    if !(x.is_finite() && lim.is_finite() && lim >= 0.0) {
        return 0.0;
    }
    x.clamp_to(-lim, lim)
}
