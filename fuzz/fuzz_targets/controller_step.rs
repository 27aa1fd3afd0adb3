//! `Controller::step` over arbitrary input sequences decoded from the fuzz bytes
//! (`tst_fuzz::controller`): never a panic, every command finite and inside the limits,
//! two controllers fed the same sequence agree bit for bit.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    tst_fuzz::controller::run(data);
});
