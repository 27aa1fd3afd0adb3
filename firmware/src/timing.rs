//! SysTick as the fixed-rate tick source and as the instruction counter.
//!
//! SysTick runs from the processor clock (25 MHz on QEMU's MPS2 boards). Under
//! `-icount shift=0` QEMU's virtual clock advances exactly 1 ns per executed instruction,
//! so one SysTick count is a fixed number of instructions (40); [`calibrate`] measures
//! that ratio instead of assuming it. On hardware the same counts are CPU cycles / 1.

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// [Hz] processor clock of the MPS2 AN386 image.
pub const CPU_HZ: f32 = 25.0e6;

/// The largest SysTick reload (24-bit counter).
const MAX_RELOAD: u32 = 0x00FF_FFFF;

/// SysTick counting down from `reload` at the processor clock.
pub struct Timer {
    syst: SYST,
    reload: u32,
}

impl Timer {
    /// Free-running at the longest period, interrupt off (for [`calibrate`]).
    pub fn new(mut syst: SYST) -> Timer {
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(MAX_RELOAD);
        syst.clear_current();
        syst.enable_counter();
        Timer {
            syst,
            reload: MAX_RELOAD,
        }
    }

    /// Wrap every `period_s` (the control period) and raise the SysTick exception, so
    /// [`Timer::wait_period`] can sleep until the next tick. `false` if the period does
    /// not fit the 24-bit counter.
    pub fn set_period(&mut self, period_s: f32) -> bool {
        let counts = period_s * CPU_HZ;
        if !(counts >= 2.0 && counts <= (MAX_RELOAD as f32 + 1.0)) {
            return false;
        }
        self.reload = counts as u32 - 1;
        self.syst.set_reload(self.reload);
        self.syst.clear_current();
        // Reading CSR clears COUNTFLAG: start the first period clean.
        let _ = self.syst.has_wrapped();
        self.syst.enable_interrupt();
        true
    }

    /// [-] counts per period.
    pub fn period_counts(&self) -> u32 {
        self.reload + 1
    }

    /// [-] the current count (counts down).
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// [-] counts elapsed since `start` (a [`Timer::now`] value), assuming less than one
    /// period has passed.
    pub fn since(&self, start: u32) -> u32 {
        let now = SYST::get_current();
        if now <= start {
            start - now
        } else {
            start + (self.reload + 1) - now
        }
    }

    /// Sleep until the current period ends. Returns `true` if it had already ended
    /// (the loop overran its deadline) and so did not wait.
    pub fn wait_period(&mut self) -> bool {
        if self.syst.has_wrapped() {
            return true;
        }
        while !self.syst.has_wrapped() {
            // The SysTick exception wakes the core; under `-icount …,sleep=off` QEMU jumps
            // the virtual clock straight to that deadline.
            cortex_m::asm::wfi();
        }
        false
    }
}

/// Run a loop of known length and return `(instructions, counts)`.
///
/// The loop is `subs; bne` executed `N` times: `2 N` instructions, plus the two SysTick
/// reads' own few, which are negligible against `N` = 1,000,000.
pub fn calibrate(timer: &Timer) -> (u32, u32) {
    const N: u32 = 1_000_000;
    let start = timer.now();
    // SAFETY: a register-only countdown loop; it touches no memory and clobbers only
    // the flags and the register it is given.
    unsafe {
        core::arch::asm!(
            "1:",
            "subs {n}, {n}, #1",
            "bne 1b",
            n = inout(reg) N => _,
            options(nomem, nostack),
        );
    }
    let counts = timer.since(start);
    (2 * N, counts)
}
