//! `Lander::tick` on arbitrary measurement sequences (see
//! `examples::fuzz::lander_ticks_from_bytes` for the encoding): no panic,
//! no error but the input errors, no non-finite command.
#![no_main]

use examples::fuzz::{harness_lander, lander_ticks_from_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut lander = harness_lander();
    lander_ticks_from_bytes(&mut lander, data);
});
