//! The device part of the vector table: the 32 external interrupts of the MPS2 AN386
//! (QEMU's `mps2-an386` models 32 NVIC lines), all on cortex-m-rt's default handler.
//!
//! Without its `device` feature cortex-m-rt fills the table to the architecture's 240
//! lines, 832 B of flash this image never uses: no interrupt is enabled here (SysTick,
//! a system exception, paces the loop). Flash and budgets: `docs/firmware.md`.

/// [-] external interrupt lines of the AN386's NVIC.
const IRQS: usize = 32;

extern "C" {
    /// cortex-m-rt's handler for any interrupt without its own (it loops).
    fn DefaultHandler();
}

/// The interrupts part of the vector table, placed by cortex-m-rt's `link.x` after the
/// 16 system exceptions.
#[allow(unsafe_code)] // the table's section and symbol name are the linker's contract
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
static __INTERRUPTS: [unsafe extern "C" fn(); IRQS] = [DefaultHandler; IRQS];
