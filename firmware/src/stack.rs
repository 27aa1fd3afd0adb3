//! Stack high-water mark by painting: fill the unused stack with a pattern at boot, and
//! later find the lowest word that no longer holds it.

/// The paint: unlikely as data (not a small integer, not a plausible float or address).
const PAINT: u32 = 0xC5AC_CE55;

/// [B] how far below the boot stack pointer to paint. The stack may grow to the end of
/// the statics (megabytes on this board); painting a bounded window keeps boot and the
/// final scan fast, and a result equal to the window is flagged as "at least".
const WINDOW_BYTES: usize = 64 * 1024;

extern "C" {
    /// Top of the stack (cortex-m-rt's `link.x`).
    static _stack_start: u32;
    /// Lowest address the stack may reach: the end of the statics (cortex-m-rt's `link.x`).
    static _stack_end: u32;
}

/// The painted region and the stack top, remembered for the scan.
pub struct Painted {
    lo: usize,
    hi: usize,
    top: usize,
}

impl Painted {
    /// Paint from the current stack pointer down to the window's bottom.
    ///
    /// Call first thing in `main`, before interrupts are enabled: everything below the
    /// stack pointer is free then, and nothing else writes there while the loop runs.
    pub fn paint() -> Painted {
        // Only the addresses of the linker symbols are taken, never their values.
        let top = core::ptr::addr_of!(_stack_start) as usize;
        let end = core::ptr::addr_of!(_stack_end) as usize;
        // Leave a few words under the stack pointer alone: the compiler may still use
        // them for this function's own spills after the read.
        let hi = (cortex_m::register::msp::read() as usize).saturating_sub(64) & !3;
        let lo = hi.saturating_sub(WINDOW_BYTES).max(end);
        let mut p = lo;
        while p < hi {
            // SAFETY: `[lo, hi)` lies between the end of the statics and the live stack
            // pointer: RAM that no object occupies yet; word aligned.
            unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
        Painted { lo, hi, top }
    }

    /// [B] deepest stack use so far (stack top minus the lowest overwritten word).
    pub fn used_bytes(&self) -> usize {
        let mut p = self.lo;
        while p < self.hi {
            // SAFETY: word-aligned RAM inside the painted window, read only.
            if unsafe { core::ptr::read_volatile(p as *const u32) } != PAINT {
                break;
            }
            p += 4;
        }
        self.top - p
    }

    /// [B] the deepest use [`Painted::used_bytes`] can report.
    pub fn ceiling_bytes(&self) -> usize {
        self.top - self.lo
    }
}
