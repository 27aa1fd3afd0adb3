//! The scenario loader over arbitrary bytes and over structured mutations of the shipped
//! scenarios (`tst_fuzz::loader`): never a panic, an error always names a field, an
//! accepted scenario is usable.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    tst_fuzz::loader::run(data);
});
