//! Flight firmware for the tethered space-tug on a Cortex-M4F (`thumbv7em-none-eabihf`).
//!
//! Runs `tst-controller` in a fixed-rate loop paced by SysTick. Its inputs come from the
//! processor-in-the-loop link (frames of `tst-link`) when the host bridge (`tst_sim::pil`)
//! is there, else from a short built-in stand-alone scene. Measurements (instructions per
//! control tick, stack high-water mark) go back over the link and to the semihosting
//! console; the exit status goes through semihosting exit. Build, run and numbers: `docs/firmware.md`.
#![no_std]
#![no_main]
#![deny(missing_docs, unsafe_op_in_unsafe_fn)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing,
    clippy::undocumented_unsafe_blocks
)]

mod link;
mod stack;
mod timing;
mod vectors;

use core::mem::MaybeUninit;

use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};
use panic_halt as _;
use tst_controller::Controller;
#[cfg(feature = "standalone")]
use tst_controller::{Config, Inputs};

use link::{Link, LinkError};
use stack::Painted;
use timing::Timer;
use tst_link::{CheckedReceiver, HostMsg, Ready, Report, TargetMsg, TickReply};

/// [B] transmit buffer: the largest target frame is a `Tick` reply (258 B of payload).
const TX_BYTES: usize = 512;
/// [-] control ticks of the stand-alone scene (no host bridge).
#[cfg(feature = "standalone")]
const STANDALONE_TICKS: u32 = 100;

/// Running per-tick measurements.
#[derive(Default)]
struct Stats {
    ticks: u32,
    step_total: u64,
    step_max: u32,
    overruns: u32,
}

impl Stats {
    fn add(&mut self, step_systicks: u32) {
        self.ticks = self.ticks.saturating_add(1);
        self.step_total = self.step_total.saturating_add(u64::from(step_systicks));
        self.step_max = self.step_max.max(step_systicks);
    }

    fn report(&self, painted: &Painted) -> Report {
        Report {
            ticks: self.ticks,
            step_systicks_total: self.step_total,
            step_systicks_max: self.step_max,
            overruns: self.overruns,
            stack_used_bytes: painted.used_bytes() as u32,
            stack_painted_bytes: painted.ceiling_bytes() as u32,
        }
    }
}

/// One console line: text pieces and unsigned numbers.
enum Piece<'a> {
    Text(&'a str),
    Num(u32),
}

/// Print a line to the semihosting console; a console that fails is not worth stopping
/// for. Hand-rolled instead of `core::fmt`, which cost 3 KiB of flash for four messages.
fn console(pieces: &[Piece<'_>]) {
    let Ok(mut out) = hio::hstdout() else {
        return;
    };
    for piece in pieces {
        let _ = match piece {
            Piece::Text(s) => out.write_all(s.as_bytes()),
            Piece::Num(n) => {
                let mut digits = [0u8; 10];
                out.write_all(decimal(*n, &mut digits))
            }
        };
    }
}

/// The decimal digits of `n`, written at the end of `buf`.
fn decimal(mut n: u32, buf: &mut [u8; 10]) -> &[u8] {
    let mut start = buf.len();
    for slot in buf.iter_mut().rev() {
        *slot = b'0' + (n % 10) as u8;
        n /= 10;
        start -= 1;
        if n == 0 {
            break;
        }
    }
    buf.get(start..).unwrap_or(&[])
}

/// End the emulation with a status.
fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached under a debugger that lets the program continue after exit.
    loop {
        cortex_m::asm::wfi();
    }
}

fn print_report(r: &Report, calib: (u32, u32)) {
    let (ci, cc) = calib;
    let mean = if r.ticks > 0 {
        // in f32, not u64: a 64-bit division would link ~1.1 KB of compiler-builtins for
        // one printed number (rounded to the nearest SysTick count either way)
        (r.step_systicks_total as f32 / r.ticks as f32 + 0.5) as u32
    } else {
        0
    };
    use Piece::{Num, Text};
    console(&[
        Text("tst-firmware: "),
        Num(r.ticks),
        Text(" ticks; Controller::step mean "),
        Num(mean),
        Text(" / max "),
        Num(r.step_systicks_max),
        Text(" SysTick counts ("),
        Num(ci),
        Text(" instructions per "),
        Num(cc),
        Text(" counts); overruns "),
        Num(r.overruns),
        Text("; stack used "),
        Num(r.stack_used_bytes),
        Text(" of "),
        Num(r.stack_painted_bytes),
        Text(" B painted\n"),
    ]);
}

#[entry]
fn main() -> ! {
    // cortex-m-rt turns these into `&'static mut` references, placed in .bss/.data:
    // the controller state and the frame buffers count as static RAM, not stack.
    static mut CONTROLLER: MaybeUninit<Controller> = MaybeUninit::uninit();
    // the receive buffer is the receiver's (`tst_link::RX_BUFFER_BYTES`); the largest
    // host frame is a `Config`
    static mut RX: CheckedReceiver = CheckedReceiver::new();
    static mut TX: [u8; TX_BYTES] = [0; TX_BYTES];

    let painted = Painted::paint();
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(false)
    };
    // cortex-m-rt's reset handler enabled the FPU (CP10/CP11 in CPACR) for this eabihf
    // target; read it back so the host can check.
    let cpacr = cp.SCB.cpacr.read();
    let mut timer = Timer::new(cp.SYST);
    let calib = timing::calibrate(&timer);
    let mut ready = Ready {
        controller_bytes: core::mem::size_of::<Controller>() as u32,
        calib_instructions: calib.0,
        calib_systicks: calib.1,
        period_systicks: 0,
        cpacr,
    };
    let Some(mut link) = Link::open() else {
        #[cfg(feature = "standalone")]
        {
            console(&[
                Piece::Text("tst-firmware: no PIL link (tst_pil.in/out); stand-alone scene, "),
                Piece::Num(STANDALONE_TICKS),
                Piece::Text(" ticks\n"),
            ]);
            let ok = standalone(CONTROLLER, &mut timer, &painted, calib);
            exit(ok)
        }
        // the flight image has no bench scene: without a host there is nothing to fly
        #[cfg(not(feature = "standalone"))]
        {
            console(&[Piece::Text(
                "tst-firmware: no PIL link (tst_pil.in/out); the stand-alone scene is in the `standalone` build\n",
            )]);
            exit(false)
        }
    };

    let config = match link.recv(RX) {
        Ok(HostMsg::Config(c)) => c,
        Ok(_) => fail(&mut link, TX, "first message must be Config"),
        Err(e) => fail(&mut link, TX, link_error(e)),
    };
    let controller = match Controller::new(config) {
        Ok(c) => CONTROLLER.write(c),
        Err(e) => {
            let _ = link.send(&TargetMsg::Rejected(e.field, e.reason), TX);
            exit(false)
        }
    };
    if !timer.set_period(config.tick_s) {
        fail(&mut link, TX, "tick_s does not fit the SysTick counter")
    }
    ready.period_systicks = timer.period_counts();
    if link.send(&TargetMsg::Ready(ready), TX).is_err() {
        exit(false)
    }

    let mut stats = Stats::default();
    loop {
        // Fixed rate: one control period per tick of target time. The host's simulated
        // devices are read at the same instant the frame is sent, so waiting first and
        // then receiving is what a sensor read at the period boundary looks like here.
        if timer.wait_period() {
            stats.overruns = stats.overruns.saturating_add(1);
        }
        match link.recv(RX) {
            Ok(HostMsg::Tick(inputs)) => {
                let start = timer.now();
                let outputs = controller.step(&inputs);
                let step_systicks = timer.since(start);
                stats.add(step_systicks);
                let reply = TargetMsg::Tick(TickReply {
                    outputs,
                    step_systicks,
                    rejects: RX.rejects(),
                });
                if link.send(&reply, TX).is_err() {
                    exit(false)
                }
            }
            Ok(HostMsg::Finish) => {
                let report = stats.report(&painted);
                print_report(&report, calib);
                let ok = link.send(&TargetMsg::Report(report), TX).is_ok();
                exit(ok)
            }
            Ok(HostMsg::Config(_)) => fail(&mut link, TX, "Config sent twice"),
            Err(e) => fail(&mut link, TX, link_error(e)),
        }
    }
}

/// Tell the host what went wrong (if the link still works) and stop.
fn fail(link: &mut Link, tx: &mut [u8], what: &'static str) -> ! {
    console(&[
        Piece::Text("tst-firmware: "),
        Piece::Text(what),
        Piece::Text("\n"),
    ]);
    let _ = link.send(&TargetMsg::Error(what), tx);
    exit(false)
}

fn link_error(e: LinkError) -> &'static str {
    match e {
        LinkError::Closed => "link closed by the host",
        LinkError::Io => "semihosting I/O error",
        LinkError::Encode => "message larger than the transmit buffer",
    }
}

/// The fixed-rate loop without a host (the bench build, feature `standalone`): the
/// scenario-of-record configuration and a steady scene (debris hanging straight behind the tug at the nominal tension), so the
/// firmware can be booted and measured on its own (`cargo run --release`).
#[cfg(feature = "standalone")]
fn standalone(
    slot: &'static mut MaybeUninit<Controller>,
    timer: &mut Timer,
    painted: &Painted,
    calib: (u32, u32),
) -> bool {
    let config = Config::scenario_of_record();
    let Ok(controller) = Controller::new(config) else {
        return false;
    };
    let controller = slot.write(controller);
    if !timer.set_period(config.tick_s) {
        return false;
    }
    let mut stats = Stats::default();
    let period_us = (config.tick_s * 1.0e6) as u64;
    for k in 0..STANDALONE_TICKS {
        if timer.wait_period() {
            stats.overruns = stats.overruns.saturating_add(1);
        }
        let inputs = scene(u64::from(k) * period_us, config.nominal_tension_n());
        let start = timer.now();
        let out = controller.step(&inputs);
        stats.add(timer.since(start));
        if !(out.reel_rate_cmd_m_s.is_finite()
            && out.offset_cmd_u_m.is_finite()
            && out.offset_cmd_v_m.is_finite())
        {
            return false;
        }
    }
    print_report(&stats.report(painted), calib);
    true
}

/// Inputs of the stand-alone scene at `t_us`: every sensor fresh and valid, the debris
/// 50 m behind the tug along `-x` with its anchor pointing at the tug.
#[cfg(feature = "standalone")]
fn scene(t_us: u64, tension_n: f32) -> Inputs {
    let mut i = Inputs {
        t_us,
        ..Default::default()
    };
    i.tug.t_us = t_us;
    i.tug.q_nb1 = [1.0, 0.0, 0.0, 0.0];
    i.tug.valid = true;
    i.pose.t_us = t_us;
    i.pose.q_b1b2 = [1.0, 0.0, 0.0, 0.0];
    i.pose.r_b1_m = [-52.2, 0.0, 0.0];
    i.pose.valid = true;
    i.tension.t_us = t_us;
    i.tension.tension_n = tension_n;
    i.tension.valid = true;
    i.direction.t_us = t_us;
    i.direction.u_b1 = [-1.0, 0.0, 0.0];
    i.direction.valid = true;
    i.winch.t_us = t_us;
    i.winch.length_m = 50.0;
    i.offset.t_us = t_us;
    i
}

/// SysTick only wakes the fixed-rate loop from `wfi`; the loop reads COUNTFLAG itself.
#[exception]
fn SysTick() {}
