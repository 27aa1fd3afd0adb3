//! Board firmware for the tethered space-tug on a NUCLEO-F446RE (STM32F446RE, Cortex-M4F).
//!
//! Wires the generic composition (`tst_board::Board`) to the MCU's peripherals: the pin map
//! is [`Nucleo`] and [`main`]'s "pin map" block, nothing else in the firmware names a pin.
//! The main loop ticks the board at the controller's rate from TIM2 and services it in
//! between (telemetry bytes, sensor frames, stage steps, load-cell polls). Pin table,
//! clocks, power and flashing: `docs/board.md`.
#![no_std]
#![no_main]
#![deny(missing_docs, unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use core::cell::Cell;
use core::convert::Infallible;

use cortex_m::peripheral::DWT;
use critical_section::Mutex;
use embedded_hal_bus::spi::ExclusiveDevice;
use panic_halt as _;
use stm32f4xx_hal::{
    dwt::{Delay, DwtExt},
    gpio::{AnyPin, Input, Output, PushPull, Speed, PA0, PA1, PB12, PB5},
    pac::{self, SPI2, TIM1, USART1, USART2},
    prelude::*,
    rcc::Config as RccConfig,
    serial::{Rx, Tx},
    spi::Spi,
    timer::{PwmChannel, C1},
};
use tst_board::{Board, BoardConfig, Hardware, Inbox, Peripherals};
use tst_controller::Config;
use tst_hal::drivers::{
    as5047::As5047Config,
    load_cell::{DataRate, Gain, LoadCellConfig},
    offset_stage::{AxisPins, OffsetStageConfig},
    stepper::StepTiming,
    winch::{RateLoopGains, WinchConfig},
    CriticalSection,
};
use tst_hal::{Clock, ErrorType, RelativePoseSample, TetherDirectionSample, TugAttitudeSample};

/// [Hz] core clock: HSE 8 MHz (the ST-LINK's MCO, bypass) through the PLL. A whole number
/// of MHz, so that the clock's cycles-to-µs division is exact.
const SYSCLK_HZ: u32 = 180_000_000;
/// [Hz] HSE input (NUCLEO-64: 8 MHz MCO from the ST-LINK, solder bridges as shipped).
const HSE_HZ: u32 = 8_000_000;
/// [Hz] drum encoder SPI clock (AS5047P: ≤ 10 MHz; 1 MHz for a cable run to the drum).
const ENCODER_SPI_HZ: u32 = 1_000_000;
/// [Hz] winch H-bridge PWM (above hearing, inside common bridges' 20–50 kHz range).
const MOTOR_PWM_HZ: u32 = 20_000;
/// [baud] telemetry UART (USART2 → ST-LINK virtual COM port): the largest frame, 348 B, in 30 ms.
const TELEMETRY_BAUD: u32 = 115_200;
/// [baud] sensor link UART (USART1 RX): one byte per 260 µs, longer than the longest
/// tick, so the polled receiver does not overrun (docs/board.md, "Sensor link").
const SENSOR_BAUD: u32 = 38_400;

/// The NUCLEO-F446RE's wiring, as types (the pins themselves are in `main`).
struct Nucleo;

impl Hardware for Nucleo {
    type Spi = ExclusiveDevice<Spi<SPI2>, PB12<Output<PushPull>>, Delay>;
    type Pwm = PwmChannel<TIM1, { C1 }>;
    type MotorDir = PB5<Output<PushPull>>;
    type Dout = PA0<Input>;
    type Sck = PA1<Output<PushPull>>;
    type StageOut = AnyPin<Output<PushPull>>;
    type StageIn = AnyPin<Input>;
    type Delay = Delay;
    type Clock = DwtClock;
    type Mask = CriticalSection;
    type Tug = Inbox<TugAttitudeSample>;
    type Pose = Inbox<RelativePoseSample>;
    type Direction = Inbox<TetherDirectionSample>;
    type Tx = Tx<USART2>;
    type Rx = Rx<USART1>;
}

/// The cycle counter's wraps, shared by every [`DwtClock`] so that all of them (the
/// runner's, the load cell's, the board's) read one time base.
static CYCLES: Mutex<Cell<Extended>> = Mutex::new(Cell::new(Extended { last: 0, high: 0 }));

/// The 32-bit cycle counter extended to 64 bits.
#[derive(Clone, Copy)]
struct Extended {
    /// [cycles] the counter at the last read
    last: u32,
    /// [cycles] the counter's wraps so far, times 2³²
    high: u64,
}

/// The monotonic clock: the DWT cycle counter (enabled by `Dwt::constrain`), extended to
/// 64 bits. It wraps every 2³² / 180 MHz = 23.8 s, so it must be read at least that
/// often: the main loop reads it at every pass.
#[derive(Clone, Copy)]
struct DwtClock;

impl ErrorType for DwtClock {
    type Error = Infallible;
}

impl Clock for DwtClock {
    fn now_us(&mut self) -> Result<u64, Infallible> {
        let cycles = critical_section::with(|cs| {
            let cell = CYCLES.borrow(cs);
            let mut e = cell.get();
            let now = DWT::cycle_count();
            if now < e.last {
                e.high += 1 << 32;
            }
            e.last = now;
            cell.set(e);
            e.high + u64::from(now)
        });
        Ok(cycles / u64::from(SYSCLK_HZ / 1_000_000))
    }
}

/// The board's configuration: the drivers' settings for this hardware.
fn board_config(tick_s: f32) -> BoardConfig {
    BoardConfig {
        winch: WinchConfig {
            // 0.2 m drum at the tether layer
            drum_circumference_m: 0.628,
            // the turn count starts at the first sample; re-referenced from the ground
            length_at_zero_m: 50.0,
            counts_increase_paying_out: true,
            max_rate_m_s: 0.5,
            max_accel_m_s2: 0.5,
            min_length_m: 20.0,
            max_length_m: 100.0,
            update_period_s: tick_s,
            gains: RateLoopGains {
                kff_duty_s_m: 1.6,
                kp_duty_s_m: 1.0,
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
            // RATE tied low on the HX711 board
            data_rate: DataRate::Sps10,
            // placeholder scale: tare and calibrate on the bench (docs/board.md)
            counts_per_newton: 2_000.0,
            offset_counts: 0,
            sck_high_ns: 1_000,
            sck_low_ns: 1_000,
        },
        stage: OffsetStageConfig {
            // 5 mm lead screw, 200-step motor, half steps
            m_per_step: 12.5e-6,
            travel_m: 0.5,
            max_rate_m_s: 0.1,
            max_accel_m_s2: 0.2,
            min_switch_position_m: -0.53,
            switch_overtravel_m: 0.005,
            homing_seek_rate_m_s: 0.02,
            homing_locate_rate_m_s: 0.002,
            homing_backoff_m: 0.002,
            max_homing_travel_m: 1.2,
            timing: StepTiming::default(),
            enable_setup_us: 1_000,
            dir_high_positive: true,
            limit_active_high: true,
        },
        load_cell_poll_us: 5_000,
        home_at_start: true,
    }
}

/// Stop here for good: the outputs keep the safe levels they were given first (motor duty
/// 0, stage drivers disabled), and the watchdog-free core waits for a reset.
fn fail_safe() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

/// Start-up, then the fixed-rate loop.
// No `#[allow(unsafe_code)]` is needed: cortex-m-rt's `#[entry]` exports this function for
// its reset handler without tripping the lint, and nothing in the firmware is unsafe.
#[cortex_m_rt::entry]
fn main() -> ! {
    // The one-time take of the peripherals: `None` only if taken before, which cannot
    // happen in this binary; the fail-safe loop rather than a panic.
    let (Some(dp), Some(cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take()) else {
        fail_safe()
    };
    let mut rcc = dp.RCC.freeze(
        RccConfig::hse(HSE_HZ.Hz())
            .bypass_hse_oscillator()
            .sysclk(SYSCLK_HZ.Hz()),
    );
    let dwt = cp.DWT.constrain(cp.DCB, &rcc.clocks);
    let delay = dwt.delay();

    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);

    // ---- pin map (docs/board.md has the table) -------------------------------------
    // Offset stage first, EN high (drivers disabled) from the first instant; STEP and DIR
    // start low (output data register reset value). Switches: normally closed to ground,
    // internal pull-ups, so a tripped switch or a broken wire reads high.
    let stage_u = AxisPins {
        step: gpioc.pc0.into_push_pull_output().erase(),
        dir: gpioc.pc1.into_push_pull_output().erase(),
        enable: gpioc
            .pc2
            .into_push_pull_output_in_state(stm32f4xx_hal::gpio::PinState::High)
            .erase(),
        min_limit: gpioc.pc6.into_pull_up_input().erase(),
        max_limit: gpioc.pc8.into_pull_up_input().erase(),
    };
    let stage_v = AxisPins {
        step: gpioc.pc3.into_push_pull_output().erase(),
        dir: gpioc.pc4.into_push_pull_output().erase(),
        enable: gpioc
            .pc5
            .into_push_pull_output_in_state(stm32f4xx_hal::gpio::PinState::High)
            .erase(),
        min_limit: gpioc.pc9.into_pull_up_input().erase(),
        max_limit: gpioc.pc10.into_pull_up_input().erase(),
    };
    // Winch H-bridge: PWM on PA8 (TIM1_CH1, D7), DIR on PB5 (D4).
    let (_pwm_manager, (ch1, ..)) = dp.TIM1.pwm_hz(MOTOR_PWM_HZ.Hz(), &mut rcc);
    let mut motor_pwm = ch1.with(gpioa.pa8);
    motor_pwm.set_duty(0);
    motor_pwm.enable();
    let motor_dir = gpiob.pb5.into_push_pull_output();
    // Drum encoder: SPI2 on PB13 SCK, PB14 MISO, PB15 MOSI (morpho CN10), CSn PB12.
    let sck = gpiob.pb13.into_alternate().speed(Speed::High);
    let miso = gpiob.pb14.into_alternate().speed(Speed::High);
    let mosi = gpiob.pb15.into_alternate().speed(Speed::High);
    let spi = dp.SPI2.spi(
        (Some(sck), Some(miso), Some(mosi)),
        embedded_hal::spi::MODE_1,
        ENCODER_SPI_HZ.Hz(),
        &mut rcc,
    );
    let cs = gpiob
        .pb12
        .into_push_pull_output_in_state(stm32f4xx_hal::gpio::PinState::High);
    // CSn is an STM32 GPIO: setting it cannot fail (`Infallible`).
    let Ok(encoder_spi) = ExclusiveDevice::new(spi, cs, delay);
    // HX711: DOUT on PA0 (A0), PD_SCK on PA1 (A1).
    let load_cell_dout = gpioa.pa0.into_floating_input();
    let load_cell_sck = gpioa.pa1.into_push_pull_output();
    // Telemetry: USART2 TX on PA2 (ST-LINK VCP). Sensor link: USART1 RX on PA10 (D2).
    let Ok(telemetry_tx) = dp.USART2.tx(gpioa.pa2, TELEMETRY_BAUD.bps(), &mut rcc) else {
        fail_safe()
    };
    let Ok(sensor_rx) = dp.USART1.rx(gpioa.pa10, SENSOR_BAUD.bps(), &mut rcc) else {
        fail_safe()
    };
    // Heartbeat: LD2 (PA5) toggles at every tick.
    let mut led = gpioa.pa5.into_push_pull_output();
    // Control tick: TIM2 (32-bit) counting µs, one update per controller period.
    let mut tick_timer = dp.TIM2.counter_us(&mut rcc);
    // ---------------------------------------------------------------------------------

    let controller = Config::scenario_of_record();
    let tick_us = (controller.tick_s * 1.0e6) as u32;
    let hw = Peripherals::<Nucleo> {
        encoder_spi,
        motor_pwm,
        motor_dir,
        load_cell_dout,
        load_cell_sck,
        stage_u,
        stage_v,
        delay,
        clock: DwtClock,
        mask: CriticalSection,
        tug: Inbox::new(),
        pose: Inbox::new(),
        direction: Inbox::new(),
        telemetry_tx,
        sensor_rx,
    };
    let Ok(board) = Board::new(hw, controller, board_config(controller.tick_s)) else {
        fail_safe()
    };
    // The board's state (controller, drivers, frame buffers) moves to a static, so that
    // `llvm-size` counts it as RAM and the loop runs on a small stack. `None` only on a
    // second call, which this start-up never makes.
    let Some(board) = cortex_m::singleton!(: Board<Nucleo> = board) else {
        fail_safe()
    };
    if tick_timer.start(tick_us.micros()).is_err() {
        fail_safe()
    }

    loop {
        if tick_timer.wait().is_ok() {
            board.tick();
            led.toggle();
        }
        board.service();
    }
}
