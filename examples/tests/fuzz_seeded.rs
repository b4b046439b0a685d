//! The fuzz target's harness on stable: seeded random byte strings, a
//! bounded run (a few thousand ticks), in every `cargo test`. The
//! coverage-guided run is `cargo +nightly fuzz run lander_tick` in `fuzz/`.

use examples::fuzz::{MAX_TICKS, harness_lander, lander_ticks_from_bytes};
use landing::Phase;
use landing_sim::Rng;

#[test]
fn seeded_byte_strings_never_break_the_lander() {
    let mut rng = Rng::new(7);
    let mut flew = 0;
    for _ in 0..24 {
        // Byte strings of every length up to a full harness run.
        let len = (rng.next_u64() % (MAX_TICKS as u64 * 20)) as usize;
        let data: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        let mut lander = harness_lander();
        let phases = lander_ticks_from_bytes(&mut lander, &data);
        if phases.iter().any(|p| *p != Phase::Settle) {
            flew += 1;
        }
    }
    // The bytes must reach the controller, not only the input checks.
    assert!(flew >= 6, "only {flew} of 24 runs got past settling");
}
