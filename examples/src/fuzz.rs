//! The tick harness shared by the coverage-guided fuzz target
//! (`fuzz/fuzz_targets/lander_tick.rs`, cargo-fuzz on a nightly toolchain)
//! and its stable stand-in (`examples/tests/fuzz_seeded.rs`, seeded random
//! bytes, run by `cargo test`): arbitrary bytes become a sequence of
//! `Lander::tick` inputs -- measurements present or missing, plausible or
//! any f64 at all, timestamps stepping, stalling or going backwards.

use landing::{Lander, LanderConfig, LanderError, LanderInput, Phase, SampleTimes};
use nalgebra::{Vector2, Vector3, Vector4};

/// Ticks one byte string can drive, at most.
pub const MAX_TICKS: usize = 400;

/// Runs the ticks `data` encodes through `lander` and panics on anything
/// the lander promises never to do: a panic inside it, an error other than
/// the input errors, or a non-finite command. Returns the phases it went
/// through, in order.
///
/// Per tick: a time byte (five in eight step 10 ms, then a random step, a
/// step back, or any f64), a presence byte (each position and the attitude
/// present three times in four, the platform's velocity one in four, a
/// take-off asked for one in four), and the values (one in eight any f64,
/// the rest plausible), and the times the vehicle's and the platform's
/// positions were taken (none, up to 0.3 s old, or any f64), and an IMU
/// sample (none, about 10 ms of hover, or any f64 in places), a camera's
/// view of the pad and a range (each one tick in four, ranges negative too),
/// a deck's attitude and rates (each one tick in four, rates up to beyond
/// any platform's), the attitude's time, and the positions' reported
/// accuracies (each one tick in four, with or without their sample).
pub fn lander_ticks_from_bytes(lander: &mut Lander, data: &[u8]) -> Vec<Phase> {
    let mut r = Reader { data, pos: 0 };
    let mut time_s = 0.0;
    let mut phases = Vec::new();
    let mut ticks = 0;
    while !r.done() && ticks < MAX_TICKS {
        ticks += 1;
        time_s = match r.byte() % 8 {
            0..=4 => time_s + 0.01,
            5 => time_s + 0.001 + 0.1 * r.unit(),
            6 => time_s - r.unit(),
            _ => r.raw(),
        };
        let present = r.byte();
        let has = |i: u32| (present >> (2 * i)) & 3 != 0;
        let vehicle = Vector3::new(2.0, 2.0, 2.0);
        let pad = Vector3::new(4.0, 6.0, 0.1);
        let input = LanderInput {
            time_s,
            vehicle_position_m: has(0).then(|| r.vector(&vehicle, 0.5)),
            vehicle_attitude: has(1).then(|| Vector4::new(1.0, 0.0, 0.0, 0.0) + r.vector4(0.1)),
            platform_position_m: has(2).then(|| r.vector(&pad, 0.5)),
            platform_velocity_mps: (present >> 6 == 1).then(|| r.vector(&Vector3::zeros(), 0.5)),
            pad_in_camera_m: r
                .some()
                .then(|| r.vector(&Vector3::new(0.0, 0.0, 1.5), 0.5)),
            range_m: r.some().then(|| r.value(1.5, 2.0)),
            platform_attitude: r
                .some()
                .then(|| Vector4::new(1.0, 0.0, 0.0, 0.0) + r.vector4(0.2)),
            // Up to 12 rad/s: some beyond any platform's.
            platform_rates_radps: r.some().then(|| r.vector(&Vector3::zeros(), 7.0)),
            sample_times: SampleTimes {
                vehicle_position_s: r.sample_time(time_s),
                platform_position_s: r.sample_time(time_s),
                platform_attitude_s: r.sample_time(time_s),
                ..SampleTimes::default()
            },
            imu: r.imu(),
            vehicle_position_accuracy_m: r.some().then(|| r.accuracy()),
            platform_position_accuracy_m: r.some().then(|| r.accuracy()),
        };
        match lander.tick(&input) {
            Ok(out) => {
                assert!(
                    out.command.is_finite(),
                    "non-finite command from {input:?}: {out:?}"
                );
                if phases.last() != Some(&out.phase) {
                    phases.push(out.phase);
                }
            }
            Err(
                LanderError::TimeNotIncreasing { .. }
                | LanderError::BadMeasurement(_)
                | LanderError::ImplausibleMeasurement { .. }
                | LanderError::BadSampleTime { .. }
                | LanderError::BadImu(_)
                | LanderError::AccuracyWithoutSample(_)
                | LanderError::NotInitialised,
            ) => {}
            Err(e) => panic!("unexpected error {e} from {input:?}"),
        }
        if present >> 6 == 3 {
            // Legal only when landed; any other time an error that changes nothing.
            let _ = lander.take_off();
        }
    }
    phases
}

/// The lander the harness drives: short horizon, real-time QP budget, the
/// deck predictor on (so that the deck's inputs are fused).
pub fn harness_lander() -> Lander {
    Lander::new({
        let mut c = LanderConfig::default();
        c.horizon = 10;
        c.estimator.deck = Some(Default::default());
        c
    })
    .expect("the default configuration is valid")
}

/// Bytes as numbers; zeros once they run out.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }

    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// In [0, 1).
    fn unit(&mut self) -> f64 {
        self.byte() as f64 / 256.0
    }

    /// Any f64 at all (NaN, infinities, subnormals included).
    fn raw(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.byte();
        }
        f64::from_le_bytes(b)
    }

    /// Mostly `base` perturbed by up to `scale`; one value in eight raw.
    fn value(&mut self, base: f64, scale: f64) -> f64 {
        match self.byte() % 8 {
            0 => self.raw(),
            _ => base + scale * (2.0 * self.unit() - 1.0),
        }
    }

    /// Whether an optional sample is there: one time in four.
    fn some(&mut self) -> bool {
        self.byte().is_multiple_of(4)
    }

    /// What the IMU integrated: none half the time, else mostly about 10 ms
    /// of hover, each value one in eight any f64.
    fn imu(&mut self) -> Option<quad_model::ImuSample> {
        if self.byte().is_multiple_of(2) {
            return None;
        }
        let interval_s = self.value(0.01, 0.01);
        let delta_angle_rad = Vector3::new(
            self.value(0.0, 0.01),
            self.value(0.0, 0.01),
            self.value(0.0, 0.01),
        );
        let delta_velocity_mps = Vector3::new(
            self.value(0.0, 0.05),
            self.value(0.0, 0.05),
            self.value(0.098, 0.05),
        );
        Some(quad_model::ImuSample {
            interval_s,
            delta_angle_rad,
            delta_velocity_mps,
        })
    }

    /// When a sample was taken: none half the time, else mostly up to
    /// 0.3 s before `now_s`, one in eight any f64.
    fn sample_time(&mut self, now_s: f64) -> Option<f64> {
        match self.byte() % 16 {
            0..=7 => None,
            8 => Some(self.raw()),
            _ => Some(now_s - 0.3 * self.unit()),
        }
    }

    fn vector(&mut self, base: &Vector3<f64>, scale: f64) -> Vector3<f64> {
        Vector3::new(
            self.value(base[0], scale),
            self.value(base[1], scale),
            self.value(base[2], scale),
        )
    }

    /// A reported horizontal and vertical accuracy: mostly 0-0.11 m, some
    /// negative or zero, one value in eight any f64.
    fn accuracy(&mut self) -> Vector2<f64> {
        Vector2::new(self.value(0.05, 0.06), self.value(0.05, 0.06))
    }

    fn vector4(&mut self, scale: f64) -> Vector4<f64> {
        Vector4::new(
            self.value(0.0, scale),
            self.value(0.0, scale),
            self.value(0.0, scale),
            self.value(0.0, scale),
        )
    }
}
