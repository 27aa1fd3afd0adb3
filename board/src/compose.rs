//! The composition: the `tst-hal` drivers built from embedded-hal peripherals, owned by the
//! controller's [`Runner`], and the board's fixed-rate tick and service passes around it.
//!
//! Everything here is generic over the embedded-hal traits (through [`Hardware`]), so it
//! builds and is tested on the host with `embedded-hal-mock` (`tests/`); `main.rs` names the
//! NUCLEO-F446RE's peripherals and nothing else.
//!
//! # One tick ([`Board::tick`], once per control period)
//! 1. **Offset stage poll**: refreshes the stage's time stamp (its readback is "as of the
//!    last poll") and issues a step if one is due (at most one STEP pulse).
//! 2. **Read → step → write**: [`Runner::tick`] reads every device (clock, the three link
//!    sensors, the load cell, which clocks out a conversion if one is ready, the winch and
//!    stage readbacks), steps the controller and writes the reel-rate and offset commands
//!    (stored by the drivers, no bus traffic).
//! 3. **Winch cycle**: [`WinchDrive::update`] samples the drum encoder (three SPI frames),
//!    runs the rate loop on the command just written and sets the motor's DIR and duty. Its
//!    reading is the one the next tick reads, stamped with this cycle's time.
//! 4. **Telemetry frame**: a [`BoardTelemetry`] frame is encoded and its first bytes handed
//!    to the UART; the rest go out in the service passes.
//!
//! No step of the tick waits longer than one SPI frame (the encoder's CS delays, at most
//! 10 µs each), one HX711 frame (about 55 µs, only when a conversion is ready) or one STEP
//! pulse: the drivers guarantee it and the composition adds no wait.
//!
//! # Between ticks ([`Board::service`], as often as the main loop runs)
//! The telemetry bytes, the sensor frames (decoded, stamped and delivered to the link
//! sensors), the offset stage's steps at the deadline it asks for (homing, then motion),
//! and the load cell's polls every `load_cell_poll_us` (fresher conversion stamps).

use core::fmt;

use embedded_hal::{
    delay::DelayNs,
    digital::{InputPin, OutputPin},
    pwm::SetDutyCycle,
    spi::SpiDevice,
};
use embedded_hal_nb::serial;
use tst_controller::{Config, Controller, Runner, RunnerDevices};
use tst_hal::drivers::{
    as5047::{As5047, As5047Config},
    load_cell::{self, LoadCell, LoadCellConfig},
    offset_stage::{self, AxisPins, OffsetStage, OffsetStageConfig},
    winch::{HBridge, MotorError, WinchConfig, WinchDrive},
    InterruptFree,
};
use tst_hal::{
    Clock, Error, ErrorKind, FieldError, RelativePoseSample, RelativePoseSensor,
    TetherDirectionSample, TetherDirectionSensor, TugAttitudeSample, TugAttitudeSensor,
};

use crate::inbox::Deliver;
use crate::link::{BoardTelemetry, FrameRx, FrameTx, SensorMsg};
use crate::stage::{StageSlot, StageState};

/// [-] sensor frames taken in one service pass at most (each pass is short).
pub const FRAMES_PER_SERVICE: usize = 4;

/// The board's peripheral types: one implementation names a board's whole wiring (the
/// NUCLEO-F446RE in `main.rs`, the mocks in the tests).
pub trait Hardware {
    /// The drum encoder's SPI device (mode 1, ≤ 10 MHz, owning CSn).
    type Spi: SpiDevice<u8>;
    /// The winch H-bridge's PWM input.
    type Pwm: SetDutyCycle;
    /// The winch H-bridge's direction input.
    type MotorDir: OutputPin;
    /// The HX711's DOUT.
    type Dout: InputPin;
    /// The HX711's PD_SCK.
    type Sck: OutputPin;
    /// The offset stage's STEP, DIR and EN outputs (both axes).
    type StageOut: OutputPin;
    /// The offset stage's limit-switch inputs (both axes).
    type StageIn: InputPin;
    /// A nanosecond delay; each driver gets its own copy.
    type Delay: DelayNs + Clone;
    /// The monotonic clock; the runner, the load cell and the board each get a copy, all on
    /// one time base.
    type Clock: Clock + Clone;
    /// The interrupt mask around the HX711's PD_SCK high phases.
    type Mask: InterruptFree;
    /// The tug attitude (ADCS) sensor: a link inbox or `NotConnected`.
    type Tug: TugAttitudeSensor + Deliver<TugAttitudeSample>;
    /// The relative-pose sensor: a link inbox or `NotConnected`.
    type Pose: RelativePoseSensor + Deliver<RelativePoseSample>;
    /// The tether direction sensor: a link inbox or `NotConnected`.
    type Direction: TetherDirectionSensor + Deliver<TetherDirectionSample>;
    /// The telemetry UART's transmitter.
    type Tx: serial::Write<u8>;
    /// The sensor link UART's receiver.
    type Rx: serial::Read<u8>;
}

/// The peripherals of a board, as [`Board::new`] takes them.
pub struct Peripherals<H: Hardware> {
    /// [-] drum encoder SPI device
    pub encoder_spi: H::Spi,
    /// [-] winch motor PWM
    pub motor_pwm: H::Pwm,
    /// [-] winch motor direction
    pub motor_dir: H::MotorDir,
    /// [-] HX711 DOUT
    pub load_cell_dout: H::Dout,
    /// [-] HX711 PD_SCK
    pub load_cell_sck: H::Sck,
    /// [-] offset stage axis `u` (STEP, DIR, EN, MIN, MAX)
    pub stage_u: AxisPins<H::StageOut, H::StageIn>,
    /// [-] offset stage axis `v`
    pub stage_v: AxisPins<H::StageOut, H::StageIn>,
    /// [-] the delay, copied to each driver
    pub delay: H::Delay,
    /// [-] the clock, copied to each user
    pub clock: H::Clock,
    /// [-] the interrupt mask of the load cell
    pub mask: H::Mask,
    /// [-] tug attitude sensor
    pub tug: H::Tug,
    /// [-] relative-pose sensor
    pub pose: H::Pose,
    /// [-] tether direction sensor
    pub direction: H::Direction,
    /// [-] telemetry transmitter
    pub telemetry_tx: H::Tx,
    /// [-] sensor link receiver
    pub sensor_rx: H::Rx,
}

/// The drivers' settings and the service loop's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardConfig {
    /// [-] the winch drive (its `update_period_s` must be the controller's `tick_s`)
    pub winch: WinchConfig,
    /// [-] the H-bridge's DIR pin high pays tether out
    pub dir_high_pays_out: bool,
    /// [-] the drum encoder's CS timing
    pub encoder: As5047Config,
    /// [-] the load cell
    pub load_cell: LoadCellConfig,
    /// [-] the offset stage
    pub stage: OffsetStageConfig,
    /// [µs] period of the load cell's polls between ticks; at most the conversion period
    pub load_cell_poll_us: u32,
    /// [-] start homing the offset stage at start-up (else it stays unhomed, refusing
    /// commands, until [`Board::start_homing`])
    pub home_at_start: bool,
}

impl BoardConfig {
    /// Check the fields the drivers do not check themselves against the controller's
    /// `tick_s` [s]; the error names the first bad one.
    pub fn validate(&self, tick_s: f32) -> Result<(), FieldError> {
        let matches = tick_s.is_finite()
            && tick_s > 0.0
            && (self.winch.update_period_s - tick_s).abs() <= 1.0e-6 * tick_s;
        if !matches {
            return Err(FieldError::new(
                "winch.update_period_s",
                "must equal the controller's tick_s (the winch cycles once per tick)",
            ));
        }
        let conversion_us = self.load_cell.data_rate.period_us();
        if self.load_cell_poll_us == 0 || u64::from(self.load_cell_poll_us) > conversion_us {
            return Err(FieldError::new(
                "load_cell_poll_us",
                "must be 1..= the conversion period (poll at least at the data rate)",
            ));
        }
        Ok(())
    }
}

/// The part of the board that refused to be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The board's own settings ([`BoardConfig`]).
    Board,
    /// The winch motor's H-bridge.
    Motor,
    /// The offset stage.
    OffsetStage,
    /// The drum encoder.
    Encoder,
    /// The winch drive.
    Winch,
    /// The load cell.
    LoadCell,
    /// The flight controller.
    Controller,
}

/// Why [`Board::new`] refused. The actuators are put in their safe state first (motor duty
/// 0, stage drivers de-energised), so whatever fails after them leaves them safe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuildError {
    /// A configuration field was refused.
    Config {
        /// [-] whose configuration
        part: Part,
        /// [-] which field and why
        error: FieldError,
    },
    /// A pin or peripheral failed while the part was put in its safe state.
    Device {
        /// [-] which part
        part: Part,
        /// [-] how it failed
        kind: ErrorKind,
    },
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuildError::Config { part, error } => write!(f, "{part:?}: {error}"),
            BuildError::Device { part, kind } => write!(f, "{part:?}: {kind}"),
        }
    }
}

impl core::error::Error for BuildError {}

/// The winch drive of a board.
pub type Drive<H> = WinchDrive<
    <H as Hardware>::Pwm,
    <H as Hardware>::MotorDir,
    <H as Hardware>::Spi,
    <H as Hardware>::Delay,
>;
/// The load cell of a board.
pub type Cell<H> = LoadCell<
    <H as Hardware>::Dout,
    <H as Hardware>::Sck,
    <H as Hardware>::Delay,
    <H as Hardware>::Clock,
    <H as Hardware>::Mask,
>;
/// The offset stage of a board.
pub type Stage<H> =
    StageSlot<<H as Hardware>::StageOut, <H as Hardware>::StageIn, <H as Hardware>::Delay>;
/// The controller's runner over a board's devices.
pub type BoardRunner<H> = Runner<
    <H as Hardware>::Clock,
    <H as Hardware>::Tug,
    <H as Hardware>::Pose,
    Cell<H>,
    <H as Hardware>::Direction,
    Drive<H>,
    Stage<H>,
>;

/// The board: the runner over the drivers, the two links and the service schedule.
pub struct Board<H: Hardware> {
    runner: BoardRunner<H>,
    clock: H::Clock,
    tx: FrameTx<H::Tx>,
    rx: FrameRx<H::Rx>,
    /// [s] nominal tick period (the winch's first cycle)
    tick_s: f32,
    /// [µs] period of the load cell's polls between ticks
    load_cell_poll_us: u64,
    /// [µs] next load cell poll between ticks
    next_load_cell_us: u64,
    /// [ns] when the offset stage wants its next poll; `None`: not until a command
    stage_due_ns: Option<u64>,
    /// [µs] time of the last winch cycle
    last_cycle_us: Option<u64>,
    ticks: u32,
    winch_cycle_error: Option<ErrorKind>,
    stage_error: Option<ErrorKind>,
    load_cell_error: Option<ErrorKind>,
    clock_errors: u32,
    /// [µs] duration of the last tick
    last_tick_us: u32,
    last: BoardTelemetry,
}

impl<H: Hardware> Board<H> {
    /// Build the drivers from `hw`, the controller from `controller`, and the board.
    ///
    /// The actuators first, each put in its safe state by its driver (winch motor at duty
    /// 0; offset stage STEP low and EN high, de-energised), then the encoder and the winch
    /// drive, the load cell (PD_SCK low), and the controller. With `home_at_start` the
    /// stage starts homing at the first service pass.
    pub fn new(
        hw: Peripherals<H>,
        controller: Config,
        config: BoardConfig,
    ) -> Result<Self, BuildError> {
        config
            .validate(controller.tick_s)
            .map_err(|error| BuildError::Config {
                part: Part::Board,
                error,
            })?;
        let motor =
            HBridge::new(hw.motor_pwm, hw.motor_dir, config.dir_high_pays_out).map_err(|r| {
                BuildError::Device {
                    part: Part::Motor,
                    kind: motor_kind(&r.error),
                }
            })?;
        let stage = OffsetStage::new(hw.stage_u, hw.stage_v, hw.delay.clone(), config.stage)
            .map_err(|r| match r.error {
                offset_stage::Error::Config(error) => BuildError::Config {
                    part: Part::OffsetStage,
                    error,
                },
                e => BuildError::Device {
                    part: Part::OffsetStage,
                    kind: e.kind(),
                },
            })?;
        let encoder =
            As5047::new(hw.encoder_spi, hw.delay.clone(), config.encoder).map_err(|r| {
                BuildError::Config {
                    part: Part::Encoder,
                    error: r.error,
                }
            })?;
        let winch =
            WinchDrive::new(motor, encoder, config.winch).map_err(|r| BuildError::Config {
                part: Part::Winch,
                error: r.error,
            })?;
        let cell = LoadCell::new(
            hw.load_cell_dout,
            hw.load_cell_sck,
            hw.delay,
            hw.clock.clone(),
            hw.mask,
            config.load_cell,
        )
        .map_err(|r| match r.error {
            load_cell::Error::Config(error) => BuildError::Config {
                part: Part::LoadCell,
                error,
            },
            e => BuildError::Device {
                part: Part::LoadCell,
                kind: e.kind(),
            },
        })?;
        let tick_s = controller.tick_s;
        let controller = Controller::new(controller).map_err(|error| BuildError::Config {
            part: Part::Controller,
            error,
        })?;
        let mut offset = StageSlot::new(stage);
        let stage_due_ns = if config.home_at_start && offset.start_homing() {
            Some(0)
        } else {
            None
        };
        let devices = RunnerDevices {
            clock: hw.clock.clone(),
            tug: hw.tug,
            pose: hw.pose,
            tension: cell,
            direction: hw.direction,
            winch,
            offset,
        };
        Ok(Self {
            runner: Runner::new(devices, controller),
            clock: hw.clock,
            tx: FrameTx::new(hw.telemetry_tx),
            rx: FrameRx::new(hw.sensor_rx),
            tick_s,
            load_cell_poll_us: u64::from(config.load_cell_poll_us),
            next_load_cell_us: 0,
            stage_due_ns,
            last_cycle_us: None,
            ticks: 0,
            winch_cycle_error: None,
            stage_error: None,
            load_cell_error: None,
            clock_errors: 0,
            last_tick_us: 0,
            last: BoardTelemetry::default(),
        })
    }

    /// One control tick: stage poll → read → step → write → winch cycle → telemetry frame
    /// (module documentation). Returns the frame's content.
    pub fn tick(&mut self) -> &BoardTelemetry {
        let start_us = self.now_us();
        if let Some(now_us) = start_us {
            // The stage's readback is as of its last poll: poll it now, whatever is due.
            self.poll_stage(now_us);
        }
        let outputs = self.runner.tick();
        let writes = self.runner.write_errors();
        self.winch_cycle();
        // New targets for the stage: plan them at the next service pass.
        if let Some(now_us) = start_us {
            self.stage_due_ns = Some(now_us.saturating_mul(1_000));
        }
        self.ticks = self.ticks.saturating_add(1);
        self.last = BoardTelemetry {
            tick: self.ticks,
            t_us: start_us.unwrap_or(0),
            outputs,
            winch_write_error: writes.winch,
            offset_write_error: writes.offset,
            winch_cycle_error: self.winch_cycle_error,
            stage: self.runner.devices().offset.state(),
            stage_error: self.stage_error.take(),
            load_cell_error: self.load_cell_error.take(),
            rx_frames: self.rx.frames_count(),
            rx_rejected: self.rx.rejected_count(),
            rx_rejects: self.rx.rejects(),
            rx_missed: self.rx.missed_count(),
            tx_dropped: self.tx.dropped_count(),
            last_tick_us: self.last_tick_us,
        };
        // A refused frame is counted in `tx_dropped` of the next one.
        let _ = self.tx.start(&self.last);
        if let (Some(start), Some(end)) = (start_us, self.now_us()) {
            self.last_tick_us = u32::try_from(end.saturating_sub(start)).unwrap_or(u32::MAX);
        }
        &self.last
    }

    /// One service pass between ticks: telemetry bytes out, sensor frames in, the offset
    /// stage's step if due, the load cell's poll if due. Never waits longer than one STEP
    /// pulse or one HX711 frame.
    pub fn service(&mut self) {
        let Some(now_us) = self.now_us() else {
            return;
        };
        self.service_link(now_us);
        self.service_stage(now_us);
        self.service_load_cell(now_us);
    }

    /// [-] sequence number of the last telemetry frame started (0: none yet).
    pub fn telemetry_seq(&self) -> u16 {
        self.tx.seq()
    }

    /// The links at board time `now_us` [µs]: pending telemetry bytes to the UART, then up
    /// to [`FRAMES_PER_SERVICE`] sensor frames decoded and delivered. Returns the frames
    /// delivered.
    pub fn service_link(&mut self, now_us: u64) -> usize {
        // A UART error abandons the frame; it is counted in `tx_dropped`.
        let _ = self.tx.pump();
        let mut delivered = 0;
        for _ in 0..FRAMES_PER_SERVICE {
            match self.rx.poll(now_us) {
                Ok(Some(received)) => {
                    self.deliver(received.msg);
                    delivered += 1;
                }
                Ok(None) => break,
                // Counted in `rx_rejected`; the bytes after it may hold the next frame.
                Err(_) => {}
            }
        }
        delivered
    }

    /// The offset stage at board time `now_us` [µs], if its deadline has come.
    pub fn service_stage(&mut self, now_us: u64) {
        let now_ns = now_us.saturating_mul(1_000);
        if matches!(self.stage_due_ns, Some(due) if now_ns >= due) {
            self.poll_stage(now_us);
        }
    }

    /// The load cell at board time `now_us` [µs], if its poll period has passed.
    pub fn service_load_cell(&mut self, now_us: u64) {
        if now_us < self.next_load_cell_us {
            return;
        }
        self.next_load_cell_us = now_us.saturating_add(self.load_cell_poll_us);
        if let Err(e) = self.runner.devices_mut().tension.poll() {
            self.load_cell_error = Some(e.kind());
        }
    }

    /// Home the offset stage (again); the service passes run the sequence.
    pub fn start_homing(&mut self) {
        if self.runner.devices_mut().offset.start_homing() {
            self.stage_due_ns = Some(0);
        }
    }

    /// [-] where the offset stage is in its homing typestate.
    pub fn stage_state(&self) -> StageState {
        self.runner.devices().offset.state()
    }

    /// [ns] when the offset stage wants its next poll (`None`: not until a command).
    pub fn stage_due_ns(&self) -> Option<u64> {
        self.stage_due_ns
    }

    /// The content of the last telemetry frame.
    pub fn last_telemetry(&self) -> &BoardTelemetry {
        &self.last
    }

    /// [-] a telemetry frame is still going out.
    pub fn tx_busy(&self) -> bool {
        self.tx.busy()
    }

    /// [-] board clock reads that failed since start-up.
    pub fn clock_errors(&self) -> u32 {
        self.clock_errors
    }

    /// The runner: the controller and the devices.
    pub fn runner(&self) -> &BoardRunner<H> {
        &self.runner
    }

    /// The runner, mutable (e.g. to tare the load cell or re-reference the winch length).
    pub fn runner_mut(&mut self) -> &mut BoardRunner<H> {
        &mut self.runner
    }

    fn now_us(&mut self) -> Option<u64> {
        match self.clock.now_us() {
            Ok(t) => Some(t),
            Err(_) => {
                self.clock_errors = self.clock_errors.saturating_add(1);
                None
            }
        }
    }

    /// The winch drive's cycle; without a usable time its period is refused on purpose,
    /// which cuts the motor (the drive's rule for a missed cycle).
    fn winch_cycle(&mut self) {
        let now_us = self.now_us();
        let dt_s = match (now_us, self.last_cycle_us) {
            (Some(now), Some(last)) if now > last => (now - last) as f32 * 1.0e-6,
            (Some(_), None) => self.tick_s,
            _ => f32::NAN,
        };
        let t_us = now_us.or(self.last_cycle_us).unwrap_or(0);
        let result = self.runner.devices_mut().winch.update(dt_s, t_us);
        self.winch_cycle_error = result.err().map(|e| e.kind());
        if now_us.is_some() {
            self.last_cycle_us = now_us;
        }
    }

    fn poll_stage(&mut self, now_us: u64) {
        let now_ns = now_us.saturating_mul(1_000);
        match self.runner.devices_mut().offset.poll(now_ns) {
            Ok(next) => self.stage_due_ns = next,
            Err(e) => {
                self.stage_error = Some(e.kind());
                // the other axis may still want its step: at once
                self.stage_due_ns = Some(now_ns);
            }
        }
    }

    fn deliver(&mut self, msg: SensorMsg) {
        let devices = self.runner.devices_mut();
        match msg {
            SensorMsg::TugAttitude { sample, .. } => devices.tug.deliver(sample),
            SensorMsg::Pose { sample, .. } => devices.pose.deliver(sample),
            SensorMsg::Direction { sample, .. } => devices.direction.deliver(sample),
            SensorMsg::Command(command) => self.runner.command(command),
        }
    }
}

fn motor_kind<PwmE: fmt::Debug, PinE: fmt::Debug>(e: &MotorError<PwmE, PinE>) -> ErrorKind {
    e.kind()
}
