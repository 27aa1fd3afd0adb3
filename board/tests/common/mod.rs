//! The test rig: the board over `embedded-hal-mock` devices, every one of them also writing
//! into one shared, ordered log, so a test can check each device's own script (the mocks)
//! and the order of all bus traffic across devices (the log).
//!
//! The device facts are typed here again, from the datasheets, not taken from the drivers:
//! AS5047P command frames, DIAAGC layout and parity; the HX711 frame (24 data pulses, one
//! gain pulse, DOUT back high); active-low stepper enables.
#![allow(dead_code)]

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::convert::Infallible;
use std::rc::Rc;

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{self, InputPin, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use embedded_hal::spi::{self, Operation, SpiDevice};
use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as Pin};
use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as Pwm};
use embedded_hal_mock::eh1::serial::{Mock as SerialMock, Transaction as Serial};
use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as Spi};
use embedded_hal_mock::eh1::MockError;
use embedded_hal_nb::nb;
use embedded_hal_nb::serial;
use tst_board::{
    Board, BoardConfig, BoardTelemetry, Deliver, Hardware, Inbox, Peripherals, SensorMsg,
};
use tst_controller::Config;
use tst_hal::drivers::{
    as5047::As5047Config,
    load_cell::{DataRate, Gain, LoadCellConfig},
    offset_stage::{AxisPins, OffsetStageConfig},
    stepper::StepTiming,
    winch::{RateLoopGains, WinchConfig},
    InterruptFree,
};
use tst_hal::{
    Clock, ErrorType, RelativePoseSample, RelativePoseSensor, TetherDirectionSample,
    TetherDirectionSensor, TugAttitudeSample, TugAttitudeSensor,
};

// ---- device facts, typed from the datasheets ---------------------------------------------

/// AS5047P command frame "read DIAAGC" (0x3FFC, R/W = 1, even parity in bit 15).
pub const READ_DIAAGC: u16 = 0xFFFC;
/// AS5047P command frame "read ANGLECOM" (0x3FFF).
pub const READ_ANGLECOM: u16 = 0xFFFF;
/// AS5047P command frame "read NOP" (0x0000).
pub const READ_NOP: u16 = 0xC000;
/// DIAAGC of a healthy chip: LF (bit 8) set, AGC 0x80, no COF/MAGH/MAGL.
pub const DIAAGC_OK: u16 = 0x0180;
/// [counts] AS5047P counts per turn.
pub const COUNTS_PER_TURN: f32 = 16_384.0;

/// `v` (14 bits) with the even-parity bit 15 that AS5047P answers carry.
pub fn with_parity(v: u16) -> u16 {
    let v = v & 0x3FFF;
    v | (((v.count_ones() & 1) as u16) << 15)
}

// ---- the log ------------------------------------------------------------------------------

/// Every device operation, in the order it happened.
pub type Log = Rc<RefCell<Vec<String>>>;

/// The log with runs of one entry compressed to `entry ×n`.
pub fn runs(log: &[String]) -> Vec<String> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for e in log {
        match out.last_mut() {
            Some((last, n)) if last == e => *n += 1,
            _ => out.push((e.clone(), 1)),
        }
    }
    out.into_iter()
        .map(|(e, n)| if n == 1 { e } else { format!("{e} ×{n}") })
        .collect()
}

fn push(log: &Log, entry: String) {
    log.borrow_mut().push(entry);
}

// ---- logged devices -----------------------------------------------------------------------

/// [µs] the test's clock: the test moves it.
#[derive(Clone)]
pub struct FakeClock(pub Rc<Cell<u64>>);

impl ErrorType for FakeClock {
    type Error = Infallible;
}

impl Clock for FakeClock {
    fn now_us(&mut self) -> Result<u64, Infallible> {
        Ok(self.0.get())
    }
}

/// A pin mock that logs `name=H`/`name=L` for writes and `name?H`/`name?L` for reads.
pub struct LoggedPin {
    pub name: &'static str,
    pub pin: PinMock,
    pub log: Log,
}

impl digital::ErrorType for LoggedPin {
    type Error = MockError;
}

impl OutputPin for LoggedPin {
    fn set_low(&mut self) -> Result<(), MockError> {
        push(&self.log, format!("{}=L", self.name));
        self.pin.set_low()
    }
    fn set_high(&mut self) -> Result<(), MockError> {
        push(&self.log, format!("{}=H", self.name));
        self.pin.set_high()
    }
}

impl InputPin for LoggedPin {
    fn is_high(&mut self) -> Result<bool, MockError> {
        let r = self.pin.is_high();
        let level = match &r {
            Ok(true) => "H",
            Ok(false) => "L",
            Err(_) => "!",
        };
        push(&self.log, format!("{}?{level}", self.name));
        r
    }
    fn is_low(&mut self) -> Result<bool, MockError> {
        self.is_high().map(|h| !h)
    }
}

/// The PWM mock, logging `pwm.max` and `pwm=duty`.
pub struct LoggedPwm {
    pub pwm: PwmMock,
    pub log: Log,
}

impl pwm::ErrorType for LoggedPwm {
    type Error = MockError;
}

impl SetDutyCycle for LoggedPwm {
    fn max_duty_cycle(&self) -> u16 {
        push(&self.log, "pwm.max".into());
        self.pwm.max_duty_cycle()
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), MockError> {
        push(&self.log, format!("pwm={duty}"));
        self.pwm.set_duty_cycle(duty)
    }
}

/// The SPI device mock, logging `spi XXXX` (the command sent) per transaction; it fails
/// the next `fail` transactions with an overrun instead of passing them on.
pub struct LoggedSpi {
    pub spi: SpiMock<u8>,
    pub log: Log,
    pub fail: Rc<Cell<u32>>,
}

impl spi::ErrorType for LoggedSpi {
    type Error = spi::ErrorKind;
}

impl SpiDevice<u8> for LoggedSpi {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), spi::ErrorKind> {
        let sent: String = ops
            .iter()
            .filter_map(|op| match op {
                Operation::Transfer(_, tx) | Operation::Write(tx) => Some(tx.to_vec()),
                _ => None,
            })
            .flatten()
            .map(|b| format!("{b:02X}"))
            .collect();
        if self.fail.get() > 0 {
            self.fail.set(self.fail.get() - 1);
            push(&self.log, format!("spi {sent} !overrun"));
            return Err(spi::ErrorKind::Overrun);
        }
        push(&self.log, format!("spi {sent}"));
        self.spi.transaction(ops)
    }
}

/// A delay that logs `delay N` [ns] and does not wait.
#[derive(Clone)]
pub struct LoggedDelay {
    pub log: Log,
}

impl DelayNs for LoggedDelay {
    fn delay_ns(&mut self, ns: u32) {
        push(&self.log, format!("delay {ns}"));
    }
}

/// The interrupt mask, logging `mask(` and `mask)`.
pub struct LoggedMask {
    pub log: Log,
}

impl InterruptFree for LoggedMask {
    fn run<R>(&mut self, f: impl FnOnce() -> R) -> R {
        push(&self.log, "mask(".into());
        let r = f();
        push(&self.log, "mask)".into());
        r
    }
}

/// The telemetry UART mock, logging `tx` per byte taken; with `block` set, the next write
/// answers `WouldBlock` (a busy UART) without reaching the mock, logged `tx~`.
pub struct LoggedTx {
    pub tx: SerialMock<u8>,
    pub log: Log,
    pub block: Rc<Cell<bool>>,
}

impl serial::ErrorType for LoggedTx {
    type Error = serial::ErrorKind;
}

impl serial::Write<u8> for LoggedTx {
    fn write(&mut self, word: u8) -> nb::Result<(), serial::ErrorKind> {
        if self.block.replace(false) {
            push(&self.log, "tx~".into());
            return Err(nb::Error::WouldBlock);
        }
        push(&self.log, "tx".into());
        serial::Write::write(&mut self.tx, word)
    }
    fn flush(&mut self) -> nb::Result<(), serial::ErrorKind> {
        serial::Write::flush(&mut self.tx)
    }
}

/// The sensor-link UART mock (not logged: the tick never reads it).
pub type RxMock = SerialMock<u8>;

// ---- the hardware of the tests ------------------------------------------------------------

/// The mocked board; `A`, `P`, `D` are the link sensors (inboxes or `NotConnected`).
pub struct Mocked<A, P, D>(core::marker::PhantomData<(A, P, D)>);

impl<A, P, D> Hardware for Mocked<A, P, D>
where
    A: TugAttitudeSensor + Deliver<TugAttitudeSample>,
    P: RelativePoseSensor + Deliver<RelativePoseSample>,
    D: TetherDirectionSensor + Deliver<TetherDirectionSample>,
{
    type Spi = LoggedSpi;
    type Pwm = LoggedPwm;
    type MotorDir = LoggedPin;
    type Dout = LoggedPin;
    type Sck = LoggedPin;
    type StageOut = LoggedPin;
    type StageIn = LoggedPin;
    type Delay = LoggedDelay;
    type Clock = FakeClock;
    type Mask = LoggedMask;
    type Tug = A;
    type Pose = P;
    type Direction = D;
    type Tx = LoggedTx;
    type Rx = RxMock;
}

/// The board of the tests, with link inboxes.
pub type Linked =
    Mocked<Inbox<TugAttitudeSample>, Inbox<RelativePoseSample>, Inbox<TetherDirectionSample>>;

// ---- configuration ------------------------------------------------------------------------

/// [counts/N] load-cell scale of the tests.
pub const COUNTS_PER_NEWTON: f32 = 1_000.0;
/// [-] PWM full scale of the mock.
pub const MAX_DUTY: u16 = 1_000;
/// [m] drum circumference.
pub const DRUM_M: f32 = 0.628;
/// [s/m] rate-loop proportional gain.
pub const KP: f32 = 1.0;
/// [m] offset stage step (coarse, so homing and moves take few steps).
pub const M_PER_STEP: f32 = 0.001;
/// [m] where the minimum switch trips.
pub const HOME_M: f32 = -0.51;

/// The board configuration of the tests: coarse stage steps, 10 SPS load cell.
pub fn board_config() -> BoardConfig {
    BoardConfig {
        winch: WinchConfig {
            drum_circumference_m: DRUM_M,
            length_at_zero_m: 50.0,
            counts_increase_paying_out: true,
            max_rate_m_s: 0.5,
            max_accel_m_s2: 0.5,
            min_length_m: 20.0,
            max_length_m: 100.0,
            update_period_s: 0.1,
            gains: RateLoopGains {
                kff_duty_s_m: 1.6,
                kp_duty_s_m: KP,
                ki_duty_m: 2.0,
                max_duty_fraction: 0.9,
            },
            stall_min_command_m_s: 0.05,
            stall_max_counts: 2,
            stall_updates: 10,
            runaway_rate_m_s: 0.75,
        },
        dir_high_pays_out: true,
        encoder: As5047Config::default(),
        load_cell: LoadCellConfig {
            gain: Gain::A128,
            data_rate: DataRate::Sps10,
            counts_per_newton: COUNTS_PER_NEWTON,
            offset_counts: 0,
            sck_high_ns: 1_000,
            sck_low_ns: 1_000,
        },
        stage: OffsetStageConfig {
            m_per_step: M_PER_STEP,
            travel_m: 0.5,
            max_rate_m_s: 0.1,
            max_accel_m_s2: 1.0,
            min_switch_position_m: HOME_M,
            switch_overtravel_m: 0.003,
            homing_seek_rate_m_s: 0.05,
            homing_locate_rate_m_s: 0.04,
            homing_backoff_m: 0.001,
            max_homing_travel_m: 1.2,
            timing: StepTiming::default(),
            enable_setup_us: 10,
            dir_high_positive: true,
            limit_active_high: true,
        },
        load_cell_poll_us: 5_000,
        home_at_start: true,
    }
}

// ---- the rig ------------------------------------------------------------------------------

/// Names of the stage pins, in `AxisPins` order per axis.
pub const STAGE_PINS: [&str; 10] = [
    "u.step", "u.dir", "u.en", "u.min", "u.max", "v.step", "v.dir", "v.en", "v.min", "v.max",
];

/// The board and the handles of its mocks.
pub struct Rig<A, P, D>
where
    A: TugAttitudeSensor + Deliver<TugAttitudeSample>,
    P: RelativePoseSensor + Deliver<RelativePoseSample>,
    D: TetherDirectionSensor + Deliver<TetherDirectionSample>,
{
    pub board: Board<Mocked<A, P, D>>,
    pub log: Log,
    pub clock: Rc<Cell<u64>>,
    pub spi: SpiMock<u8>,
    pub spi_fail: Rc<Cell<u32>>,
    pub pwm: PwmMock,
    pub pins: HashMap<&'static str, PinMock>,
    pub tx: SerialMock<u8>,
    pub tx_block: Rc<Cell<bool>>,
    pub rx: RxMock,
    /// sequence number of the last sensor frame sent to the board
    pub sensor_seq: u16,
}

fn pin(
    name: &'static str,
    log: &Log,
    txs: &[Pin],
    pins: &mut HashMap<&'static str, PinMock>,
) -> LoggedPin {
    let mock = PinMock::new(txs);
    pins.insert(name, mock.clone());
    LoggedPin {
        name,
        pin: mock,
        log: log.clone(),
    }
}

/// What the drivers do to the pins when they are built: motor at duty 0 (after reading
/// the PWM's full scale), STEP low and EN high (de-energised) on both axes, PD_SCK low.
pub fn construction_log() -> Vec<String> {
    [
        "pwm.max", "pwm=0", "u.step=L", "u.en=H", "v.step=L", "v.en=H", "sck=L",
    ]
    .map(String::from)
    .to_vec()
}

impl<A, P, D> Rig<A, P, D>
where
    A: TugAttitudeSensor + Deliver<TugAttitudeSample>,
    P: RelativePoseSensor + Deliver<RelativePoseSample>,
    D: TetherDirectionSensor + Deliver<TetherDirectionSample>,
{
    /// The board built over fresh mocks scripted for its construction, at `t0_us` [µs].
    pub fn new(tug: A, pose: P, direction: D, config: BoardConfig, t0_us: u64) -> Self {
        let log: Log = Rc::default();
        let clock = Rc::new(Cell::new(t0_us));
        let mut pins = HashMap::new();
        let low = [Pin::set(State::Low)];
        let high = [Pin::set(State::High)];
        let axis = |p: [&'static str; 5], pins: &mut HashMap<_, _>| AxisPins {
            step: pin(p[0], &log, &low, pins),
            dir: pin(p[1], &log, &[], pins),
            enable: pin(p[2], &log, &high, pins),
            min_limit: pin(p[3], &log, &[], pins),
            max_limit: pin(p[4], &log, &[], pins),
        };
        let stage_u = axis(["u.step", "u.dir", "u.en", "u.min", "u.max"], &mut pins);
        let stage_v = axis(["v.step", "v.dir", "v.en", "v.min", "v.max"], &mut pins);
        let motor_dir = pin("mdir", &log, &[], &mut pins);
        let load_cell_dout = pin("dout", &log, &[], &mut pins);
        let load_cell_sck = pin("sck", &log, &low, &mut pins);
        let pwm = PwmMock::new(&[Pwm::max_duty_cycle(MAX_DUTY), Pwm::set_duty_cycle(0)]);
        let spi = SpiMock::new(&[]);
        let spi_fail = Rc::new(Cell::new(0));
        let tx = SerialMock::new(&[]);
        let tx_block = Rc::new(Cell::new(false));
        let rx = SerialMock::new(&[]);
        let hw = Peripherals::<Mocked<A, P, D>> {
            encoder_spi: LoggedSpi {
                spi: spi.clone(),
                log: log.clone(),
                fail: spi_fail.clone(),
            },
            motor_pwm: LoggedPwm {
                pwm: pwm.clone(),
                log: log.clone(),
            },
            motor_dir,
            load_cell_dout,
            load_cell_sck,
            stage_u,
            stage_v,
            delay: LoggedDelay { log: log.clone() },
            clock: FakeClock(clock.clone()),
            mask: LoggedMask { log: log.clone() },
            tug,
            pose,
            direction,
            telemetry_tx: LoggedTx {
                tx: tx.clone(),
                log: log.clone(),
                block: tx_block.clone(),
            },
            sensor_rx: rx.clone(),
        };
        let board = match Board::new(hw, Config::scenario_of_record(), config) {
            Ok(b) => b,
            Err(e) => panic!("board refused: {e}"),
        };
        Self {
            board,
            log,
            clock,
            spi,
            spi_fail,
            pwm,
            pins,
            tx,
            tx_block,
            rx,
            sensor_seq: 0,
        }
    }

    /// [µs] set the test clock.
    pub fn at(&mut self, t_us: u64) {
        self.clock.set(t_us);
    }

    /// Script pin `name` for what comes next (its previous script must be used up).
    pub fn expect_pin(&mut self, name: &str, txs: &[Pin]) {
        match self.pins.get_mut(name) {
            Some(p) => p.update_expectations(txs),
            None => panic!("no pin {name}"),
        }
    }

    /// Script every pin, the SPI device and the PWM as silent (no traffic expected);
    /// checks that all earlier scripts were used up.
    pub fn expect_quiet(&mut self) {
        for (name, p) in self.pins.iter_mut() {
            let mut p = p.clone();
            if std::panic::catch_unwind(move || p.update_expectations(&[])).is_err() {
                panic!(
                    "pin {name}: its script was not used up; log: {:?}",
                    self.log.borrow()
                );
            }
        }
        self.spi.update_expectations(&[]);
        self.pwm.update_expectations(&[]);
    }

    /// Take the log so far, leaving it empty.
    pub fn take_log(&mut self) -> Vec<String> {
        std::mem::take(&mut *self.log.borrow_mut())
    }

    /// Home the stage from `t_us` [µs], both minimum switches tripped at the start (so
    /// homing backs off one step, reverses and locates the trip one step later). Returns
    /// the time homing ended.
    pub fn home(&mut self, mut t_us: u64) -> u64 {
        for a in ["u", "v"] {
            let n = |p: &str| format!("{a}.{p}");
            self.expect_pin(&n("en"), &[Pin::set(State::Low)]);
            // tripped at the start; released after the back-off step; tripped again on
            // the way back
            self.expect_pin(
                &n("min"),
                &[
                    Pin::get(State::High),
                    Pin::get(State::Low),
                    Pin::get(State::High),
                ],
            );
            self.expect_pin(&n("max"), &[Pin::get(State::Low)]);
            self.expect_pin(&n("dir"), &[Pin::set(State::High), Pin::set(State::Low)]);
            self.expect_pin(&n("step"), &[Pin::set(State::High), Pin::set(State::Low)]);
        }
        for _ in 0..50 {
            let Some(due_ns) = self.board.stage_due_ns() else {
                break;
            };
            t_us = t_us.max(due_ns.div_ceil(1_000));
            self.at(t_us);
            self.board.service_stage(t_us);
        }
        t_us
    }

    /// The sensor frames `msgs`, back to back, then a pause (`WouldBlock`), delivered by one
    /// service pass at `t_us` [µs]. Returns the frames delivered.
    pub fn deliver(&mut self, msgs: &[SensorMsg], t_us: u64) -> usize {
        let mut bytes = Vec::new();
        for m in msgs {
            let mut buf = [0u8; 128];
            self.sensor_seq = self.sensor_seq.wrapping_add(1);
            match tst_link::encode_checked_frame(m, self.sensor_seq, &mut buf) {
                Ok(f) => bytes.extend_from_slice(f),
                Err(e) => panic!("sensor frame did not encode: {e}"),
            }
        }
        self.rx.update_expectations(&[
            Serial::read_many(bytes),
            Serial::read_error(nb::Error::WouldBlock),
        ]);
        self.at(t_us);
        let n = self.board.service_link(t_us);
        self.rx.done();
        n
    }

    /// One tick at `t_us` [µs] with the UART busy at its first byte, then one service pass
    /// that sends the whole frame. Returns the frame's bytes as they went out, decoded.
    pub fn tick(&mut self, t_us: u64) -> BoardTelemetry {
        self.at(t_us);
        self.tx_block.set(true);
        let sent = *self.board.tick();
        assert!(self.board.tx_busy(), "the frame waits for the busy UART");
        let mut buf = [0u8; 512];
        let seq = self.board.telemetry_seq();
        let frame = match tst_link::encode_checked_frame(&sent, seq, &mut buf) {
            Ok(f) => f.to_vec(),
            Err(e) => panic!("telemetry frame did not encode: {e}"),
        };
        self.tx
            .update_expectations(&[Serial::write_many(frame.clone())]);
        self.rx
            .update_expectations(&[Serial::read_error(nb::Error::WouldBlock)]);
        self.board.service_link(t_us);
        self.tx.done();
        self.rx.done();
        assert!(!self.board.tx_busy());
        // a checked frame: marker, sequence number, length, payload, CRC
        assert_eq!(frame[..2], tst_link::SYNC);
        let n = tst_link::payload_len([frame[4], frame[5]]);
        assert_eq!(frame.len(), tst_link::CHECKED_OVERHEAD + n);
        match tst_link::decode::<BoardTelemetry>(&frame[6..6 + n]) {
            Ok(t) => t,
            Err(e) => panic!("telemetry frame did not decode: {e}"),
        }
    }

    /// Script the drum encoder for one sample reading `angle` [counts].
    pub fn expect_encoder(&mut self, angle: u16) {
        self.spi.update_expectations(&encoder_sample(angle));
    }

    /// Script the HX711 for one frame of `code` [counts] (DOUT low: ready).
    pub fn expect_hx711_frame(&mut self, code: i32) {
        let (dout, sck) = hx711_frame(code);
        self.expect_pin("dout", &dout);
        self.expect_pin("sck", &sck);
    }

    /// Check every mock's script was used up.
    pub fn done(&mut self) {
        for p in self.pins.values_mut() {
            p.done();
        }
        self.spi.done();
        self.pwm.done();
        // `tick` and `deliver` end with their own `done()`: this checks what came after
        self.tx.update_expectations(&[]);
        self.tx.done();
        self.rx.update_expectations(&[]);
        self.rx.done();
    }
}

/// One AS5047P sample as SPI transactions: "read DIAAGC" (answer: the NOP of the previous
/// sample, 0x0000), "read ANGLECOM" (answer: DIAAGC), "read NOP" (answer: the angle); each
/// frame its own CSn transaction with tL = 400 ns before and tH = 100 ns after the clock.
pub fn encoder_sample(angle: u16) -> Vec<Spi<u8>> {
    let frame = |cmd: u16, answer: u16| {
        vec![
            Spi::transaction_start(),
            Spi::delay(400),
            Spi::transfer(cmd.to_be_bytes().to_vec(), answer.to_be_bytes().to_vec()),
            Spi::delay(100),
            Spi::transaction_end(),
        ]
    };
    [
        frame(READ_DIAAGC, 0x0000),
        frame(READ_ANGLECOM, with_parity(DIAAGC_OK)),
        frame(READ_NOP, with_parity(angle)),
    ]
    .concat()
}

/// The log of one encoder sample: three frames, each followed by tCSn = 400 ns high.
pub fn encoder_log() -> Vec<String> {
    [
        "spi FFFC",
        "delay 400",
        "spi FFFF",
        "delay 400",
        "spi C000",
        "delay 400",
    ]
    .map(String::from)
    .to_vec()
}

/// One HX711 frame of `code` [counts], channel A gain 128 next: DOUT low (ready), 24 data
/// pulses MSB first, one gain pulse, DOUT high again. `(dout, pd_sck)` scripts.
pub fn hx711_frame(code: i32) -> (Vec<Pin>, Vec<Pin>) {
    let raw = (code as u32) & 0x00FF_FFFF;
    let mut dout = vec![Pin::get(State::Low)];
    for bit in (0..24).rev() {
        let level = if raw >> bit & 1 == 1 {
            State::High
        } else {
            State::Low
        };
        dout.push(Pin::get(level));
    }
    dout.push(Pin::get(State::High));
    let sck = (0..25)
        .flat_map(|_| [Pin::set(State::High), Pin::set(State::Low)])
        .collect();
    (dout, sck)
}

/// The log of one HX711 frame: DOUT seen low, T1 200 ns, then per pulse the 1 µs high
/// phase inside the interrupt mask (DOUT sampled in it for the 24 data bits) and the 1 µs
/// low phase, then DOUT seen high.
pub fn hx711_log(code: i32) -> Vec<String> {
    let raw = (code as u32) & 0x00FF_FFFF;
    let mut log = vec!["dout?L".to_string(), "delay 200".to_string()];
    for pulse in 0..25 {
        log.extend(["mask(", "sck=H", "delay 1000"].map(String::from));
        if pulse < 24 {
            let bit = raw >> (23 - pulse) & 1;
            log.push(format!("dout?{}", if bit == 1 { "H" } else { "L" }));
        }
        log.extend(["sck=L", "mask)", "delay 1000"].map(String::from));
    }
    log.push("dout?H".into());
    log
}

/// A valid tug attitude sample (level, at rest in the orbital frame).
pub fn tug_sample() -> TugAttitudeSample {
    TugAttitudeSample {
        t_us: 999_999_999,
        q_nb1: [1.0, 0.0, 0.0, 0.0],
        omega_b1_rad_s: [0.0, 0.0, 0.001],
        omega_on_n_rad_s: [0.0, 0.0, 0.001],
        valid: true,
    }
}

/// A valid relative pose sample (debris 50 m behind).
pub fn pose_sample() -> RelativePoseSample {
    RelativePoseSample {
        t_us: 999_999_999,
        q_b1b2: [1.0, 0.0, 0.0, 0.0],
        r_b1_m: [-52.2, 0.0, 0.0],
        valid: true,
    }
}

/// A valid tether direction sample (straight back).
pub fn direction_sample() -> TetherDirectionSample {
    TetherDirectionSample {
        t_us: 999_999_999,
        u_b1: [-1.0, 0.0, 0.0],
        valid: true,
    }
}
