//! Noise adaptation on a stream whose measurement noise steps from
//! sigma = 0.02 m to 0.2 m and back: the fading-memory estimate follows it,
//! and beats a fixed filter tuned for the first level. The paper's 1/k MAP
//! estimator runs on the same stream; what it does is asserted as measured.

use aukf::{
    Adaptation, FadingMemory, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel,
    Sensor, SigmaParams, UpdateReport,
};
use nalgebra::{SMatrix, SVector, Vector3};

type V6 = SVector<f64, 6>;
const DT: f64 = 0.01;
const ACCEL_SIGMA: f64 = 0.05;

/// Constant velocity in 3-D: [p, v].
struct Cv;

impl ProcessModel<6, 6, 0> for Cv {
    fn propagate(&self, x: &V6, _u: &SVector<f64, 0>, dt: f64) -> V6 {
        let mut y = *x;
        for i in 0..3 {
            y[i] += dt * x[i + 3];
        }
        y
    }
}

struct Position;

impl MeasurementModel<6, 6, 3, 3> for Position {
    fn measure(&self, x: &V6) -> Vector3<f64> {
        x.fixed_rows::<3>(0).into_owned()
    }
}

/// xorshift64* with Box-Muller: deterministic, dependency-free normals.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn process_noise() -> SMatrix<f64, 6, 6> {
    // Discrete white-noise acceleration per axis.
    let (q11, q12, q22) = (DT.powi(4) / 4.0, DT.powi(3) / 2.0, DT * DT);
    let mut q = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        q[(i, i)] = q11;
        q[(i, i + 3)] = q12;
        q[(i + 3, i)] = q12;
        q[(i + 3, i + 3)] = q22;
    }
    q * ACCEL_SIGMA * ACCEL_SIGMA
}

fn sigma_at(t: f64) -> f64 {
    if (20.0..40.0).contains(&t) { 0.2 } else { 0.02 }
}

struct Run {
    /// Mean estimated sigma (sqrt of mean diagonal of R) over the last 5 s of each 20 s phase.
    sigma_est: [f64; 3],
    velocity_rmse: f64,
    failed: Option<String>,
}

fn run(adaptation: Adaptation) -> Run {
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams::default()),
        adaptation,
        process_noise: process_noise(),
    };
    let mut truth = V6::new(0.0, 0.0, 1.0, 0.3, -0.2, 0.0);
    let mut filter = Filter::new(Cv, config, truth, SMatrix::identity() * 0.1).unwrap();
    let mut sensor =
        Sensor::new(Position, SMatrix::identity() * 0.02f64.powi(2), Gate::Off).unwrap();
    let mut rng = Normal(0x9E37_79B9_7F4A_7C15);
    let (mut sq, mut n) = (0.0, 0usize);
    let mut sigma_sums = [(0.0, 0usize); 3];
    for k in 0..6000 {
        let t = k as f64 * DT;
        let a = Vector3::new(rng.sample(), rng.sample(), rng.sample()) * ACCEL_SIGMA;
        for i in 0..3 {
            truth[i] += DT * truth[i + 3] + 0.5 * DT * DT * a[i];
            truth[i + 3] += DT * a[i];
        }
        let sigma = sigma_at(t);
        let z = truth.fixed_rows::<3>(0)
            + Vector3::new(rng.sample(), rng.sample(), rng.sample()) * sigma;
        if let Err(e) = filter
            .predict(&SVector::zeros(), DT)
            .and_then(|_| filter.update(&mut sensor, &z).map(|_| ()))
        {
            return Run {
                sigma_est: [f64::NAN; 3],
                velocity_rmse: f64::NAN,
                failed: Some(format!("at t = {t:.2} s: {e}")),
            };
        }
        let ev = filter.state().fixed_rows::<3>(3) - truth.fixed_rows::<3>(3);
        sq += ev.norm_squared();
        n += 1;
        let phase = (t / 20.0) as usize;
        if t % 20.0 >= 15.0 {
            let r = sensor.noise();
            sigma_sums[phase].0 += ((r[(0, 0)] + r[(1, 1)] + r[(2, 2)]) / 3.0).max(0.0).sqrt();
            sigma_sums[phase].1 += 1;
        }
    }
    Run {
        sigma_est: sigma_sums.map(|(s, c)| s / c as f64),
        velocity_rmse: (sq / n as f64).sqrt(),
        failed: None,
    }
}

#[test]
fn fading_memory_follows_a_step_in_measurement_noise() {
    let fixed = run(Adaptation::None);
    let fading = run(Adaptation::FadingMemory(FadingMemory {
        warmup_updates: 200,
        ..FadingMemory::default()
    }));
    let paper = run(Adaptation::PaperMap);
    eprintln!(
        "fixed:  sigma {:?}, velocity RMSE {:.4} m/s",
        fixed.sigma_est, fixed.velocity_rmse
    );
    eprintln!(
        "fading: sigma {:?}, velocity RMSE {:.4} m/s",
        fading.sigma_est, fading.velocity_rmse
    );
    eprintln!(
        "paper:  sigma {:?}, velocity RMSE {:.4} m/s, failed {:?}",
        paper.sigma_est, paper.velocity_rmse, paper.failed
    );
    assert!(fading.failed.is_none() && fixed.failed.is_none());
    // The estimate follows each level. With b = 0.98 the estimate averages
    // ~50 samples of 3 axes: a relative spread of sqrt(2 / 150) ~ 12 % in
    // variance, 6 % in sigma, per tick; the 5 s average holds ~10
    // independent memories, ~2 % (measured: 1-2 %). 8 % is four of those.
    for (est, truth) in fading.sigma_est.iter().zip([0.02, 0.2, 0.02]) {
        assert!(
            (est - truth).abs() < 0.08 * truth,
            "estimated sigma {est} against {truth}"
        );
    }
    assert!(
        fading.velocity_rmse < 0.9 * fixed.velocity_rmse,
        "{} vs {}",
        fading.velocity_rmse,
        fixed.velocity_rmse
    );
    // The paper's 1/k estimator weights all history alike: after the noise
    // returns to 0.02 m it still believes in a level far above it (or fails).
    match paper.failed {
        Some(_) => {}
        None => assert!(
            paper.sigma_est[2] > 2.0 * 0.02,
            "paper MAP sigma at 60 s: {}",
            paper.sigma_est[2]
        ),
    }
}

/// A filter on the constant-velocity model with sigma 0.02 m sensors, at rest.
fn at_rest(adaptation: Adaptation) -> Filter<Cv, 6, 6, 0> {
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams::default()),
        adaptation,
        process_noise: process_noise(),
    };
    Filter::new(Cv, config, V6::zeros(), SMatrix::identity() * 1e-4).unwrap()
}

/// A noise set per update (a camera's, with its range) replaces the
/// configured one; a bad one is refused and changes nothing.
#[test]
fn the_configured_noise_can_follow_the_geometry() {
    let r0 = SMatrix::<f64, 3, 3>::identity() * 0.02f64.powi(2);
    let mut s: Sensor<Position, 3, 3> = Sensor::new(Position, r0, Gate::Off).unwrap();
    let far = SMatrix::<f64, 3, 3>::identity() * 0.1f64.powi(2);
    s.set_configured_noise(far).unwrap();
    assert_eq!(*s.noise(), far);
    let mut not_definite = far;
    not_definite[(1, 1)] = -1.0;
    assert!(s.set_configured_noise(not_definite).is_err());
    let mut nan = far;
    nan[(0, 0)] = f64::NAN;
    assert!(s.set_configured_noise(nan).is_err());
    assert_eq!(*s.noise(), far);
    s.reset_noise();
    assert_eq!(*s.noise(), far);
}

/// A noise referred to a new configured one keeps its ratio to it (a
/// congruence by the Cholesky factors: for diagonal noises, each variance
/// scaled by its new configured one over its old); a bad one is refused
/// and changes nothing.
#[test]
fn a_referred_noise_keeps_its_ratio_to_the_configured_one() {
    let r0 = SMatrix::<f64, 3, 3>::identity() * 0.02f64.powi(2);
    let mut s: Sensor<Position, 3, 3> = Sensor::new(Position, r0, Gate::Off).unwrap();
    let mut filter = at_rest(Adaptation::FadingMemory(FadingMemory {
        warmup_updates: 0,
        ..FadingMemory::default()
    }));
    let mut rng = Normal(5);
    for _ in 0..300 {
        let z = Vector3::new(rng.sample(), rng.sample(), rng.sample()) * 0.04;
        filter.predict(&SVector::zeros(), DT).unwrap();
        filter.update(&mut s, &z).unwrap();
    }
    let adapted = *s.noise();
    let new = SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(1e-4, 1e-4, 9e-4));
    s.refer_noise(new).unwrap();
    assert_eq!(*s.configured_noise(), new);
    for i in 0..3 {
        for j in 0..3 {
            let expected = adapted[(i, j)] * (new[(i, i)] * new[(j, j)] / 0.02f64.powi(4)).sqrt();
            assert!((s.noise()[(i, j)] - expected).abs() < 1e-15, "{i} {j}");
        }
    }
    let mut not_definite = new;
    not_definite[(2, 2)] = -1.0;
    let before = *s.noise();
    assert!(s.refer_noise(not_definite).is_err());
    assert_eq!((*s.noise(), *s.configured_noise()), (before, new));
}

/// Noise whose sigma switches between 0.01 and 0.05 m every 100 samples,
/// reported with each sample at twice its value (a pessimistic receiver),
/// on a sensor configured at 0.1. Referred to each report, the adapted
/// sigma is within 40 % of the truth 10 samples after each switch; adapted
/// alone, it is still far off (it needs tens of samples to follow).
#[test]
fn reported_accuracy_sets_the_noise_at_once() {
    let fm = Adaptation::FadingMemory(FadingMemory {
        warmup_updates: 0,
        ..FadingMemory::default()
    });
    let configured = SMatrix::<f64, 3, 3>::identity() * 0.01;
    let mut worst = [0.0f64; 2];
    for (slot, reported) in [(0, true), (1, false)] {
        let mut filter = at_rest(fm);
        let mut s = Sensor::new(Position, configured, Gate::Off).unwrap();
        let mut rng = Normal(3);
        for k in 0..1000 {
            let sigma: f64 = if (k / 100) % 2 == 0 { 0.01 } else { 0.05 };
            if reported {
                s.refer_noise(SMatrix::identity() * (2.0 * sigma).powi(2))
                    .unwrap();
            }
            let z = Vector3::new(rng.sample(), rng.sample(), rng.sample()) * sigma;
            filter.predict(&SVector::zeros(), DT).unwrap();
            filter.update(&mut s, &z).unwrap();
            if k >= 100 && k % 100 == 10 {
                let adapted = (s.noise().trace() / 3.0).sqrt();
                worst[slot] = worst[slot].max((adapted / sigma).ln().abs());
            }
        }
    }
    assert!(worst[0] < 1.4f64.ln(), "{worst:?}");
    assert!(worst[1] > 2f64.ln(), "{worst:?}");
}

/// Noise ten times the configured sigma: the ceiling holds the adapted
/// variance at four times the configured one, where without it the
/// estimate follows the noise up to about a hundred times.
#[test]
fn noise_ceiling_bounds_the_adapted_noise() {
    let r0 = 0.02f64.powi(2);
    let sensor = || Sensor::new(Position, SMatrix::identity() * r0, Gate::Off).unwrap();
    assert!(sensor().with_noise_ceiling(0.5).is_err());
    assert!(sensor().with_noise_ceiling(f64::NAN).is_err());
    let fm = Adaptation::FadingMemory(FadingMemory {
        warmup_updates: 0,
        ..FadingMemory::default()
    });
    let mut largest = [0.0f64; 2];
    for (slot, ceiling) in [(0, 4.0), (1, f64::INFINITY)] {
        let mut filter = at_rest(fm);
        let mut s = sensor().with_noise_ceiling(ceiling).unwrap();
        assert_eq!(s.noise_ceiling(), ceiling);
        let mut rng = Normal(7);
        for _ in 0..1000 {
            let z = Vector3::new(rng.sample(), rng.sample(), rng.sample()) * 0.2;
            filter.predict(&SVector::zeros(), DT).unwrap();
            filter.update(&mut s, &z).unwrap();
            let top = (0..3).map(|i| s.noise()[(i, i)]).fold(0.0, f64::max);
            largest[slot] = largest[slot].max(top / r0);
        }
    }
    // Scaling back makes the bound exact (to rounding).
    assert!(largest[0] <= 4.0 * (1.0 + 1e-12), "{largest:?}");
    assert!(largest[0] > 3.9, "{largest:?}");
    // sigma 0.2 against 0.02: a ratio of 100 in variance, +-50 % for a
    // memory of ~50 samples at its largest.
    assert!(largest[1] > 50.0, "{largest:?}");
}

/// `steps` samples of a point at rest, 0.02 m noise, that jumps by 1 m in x
/// at the hundredth and stays there; each update's report.
fn fly_a_jump(
    filter: &mut Filter<Cv, 6, 6, 0>,
    s: &mut Sensor<Position, 3, 3>,
    steps: usize,
) -> Vec<UpdateReport<3>> {
    let mut rng = Normal(11);
    (0..steps)
        .map(|k| {
            let jump = if k >= 100 { 1.0 } else { 0.0 };
            let z = Vector3::new(jump, 0.0, 0.0)
                + Vector3::new(rng.sample(), rng.sample(), rng.sample()) * 0.02;
            filter.predict(&SVector::zeros(), DT).unwrap();
            filter.update(s, &z).unwrap()
        })
        .collect()
}

/// The measured point jumps by 1 m (50 sigma) and stays there, as after a
/// dropout or when the model stops matching. A shut gate keeps the filter
/// at the old point for good; a gate that reopens after five rejections
/// fuses the new point, and the estimate heads for it (an over-confident
/// constant-velocity filter overshoots and rings on the way).
#[test]
fn reopened_gate_follows_a_jump() {
    let r0 = SMatrix::identity() * 0.02f64.powi(2);
    let gate = Gate::ChiSquare(0.9999);
    for reopen in [0, 5] {
        let mut filter = at_rest(Adaptation::None);
        let mut s = Sensor::new(Position, r0, gate)
            .unwrap()
            .with_gate_reopening(reopen);
        let reports = fly_a_jump(&mut filter, &mut s, 300);
        let x = filter.state()[0];
        if reopen == 0 {
            assert!(reports[100..].iter().all(|r| r.rejected && !r.forced));
            assert!(x.abs() < 0.05, "shut gate: x = {x}");
        } else {
            assert!(reports[100..105].iter().all(|r| r.rejected));
            assert!(reports[105].forced && !reports[105].rejected);
            // Two seconds on it is within a fifth of the jump (measured
            // 1.15 here, ringing); the shut gate is a whole jump away.
            assert!((x - 1.0).abs() < 0.2, "reopening gate: x = {x}");
            // Never shut for longer than the five rejections it allows.
            let longest = reports[105..]
                .iter()
                .fold((0, 0), |(run, top), r| {
                    let run = if r.rejected { run + 1 } else { 0 };
                    (run, top.max(run))
                })
                .1;
            assert!(longest <= 5, "{longest} rejections in a row");
        }
    }
}

/// Rejected samples that agree with one another reopen the gate after two
/// (the jump of [`reopened_gate_follows_a_jump`] is fused at its third
/// sample, not its sixth); a burst of noise ten times the configured one,
/// its rejected samples scattered about the estimate, is forced in far
/// less often than by a count of two.
#[test]
fn agreeing_rejections_reopen_the_gate_and_a_bursts_do_not() {
    let r0 = SMatrix::identity() * 0.02f64.powi(2);
    let gate = Gate::ChiSquare(0.9999);
    let mut filter = at_rest(Adaptation::None);
    let mut s = Sensor::new(Position, r0, gate)
        .unwrap()
        .with_gate_reopening(5)
        .with_gate_reopening_on_agreement(2);
    let reports = fly_a_jump(&mut filter, &mut s, 200);
    assert!(reports[100..102].iter().all(|r| r.rejected));
    assert!(reports[102].forced && !reports[102].rejected);
    let forced_in_burst = |agreeing: bool| {
        let mut filter = at_rest(Adaptation::None);
        let s = Sensor::new(Position, r0, gate).unwrap();
        let mut s = if agreeing {
            s.with_gate_reopening_on_agreement(2)
        } else {
            s.with_gate_reopening(2)
        };
        let mut rng = Normal(5);
        (0..400)
            .filter(|_| {
                let z = Vector3::new(rng.sample(), rng.sample(), rng.sample()) * 0.2;
                filter.predict(&SVector::zeros(), DT).unwrap();
                filter.update(&mut s, &z).unwrap().forced
            })
            .count()
    };
    let (agreeing, counted) = (forced_in_burst(true), forced_in_burst(false));
    assert!(counted > 100, "{counted} forced by a count of two");
    assert!(
        4 * agreeing < counted,
        "{agreeing} forced on agreement, {counted} on a count"
    );
}

/// A sensor at 5 Hz beside one at 100 Hz, both configured at four times
/// their sigma (0.08 m against 0.02 m): after 60 of its own samples the
/// slow one has come as far as the quick one after 60 of its own (to 5 %),
/// both within 50 % of the truth. A memory counted in the filter's updates
/// of every sensor would leave the slow one, after its 12 s, still at more
/// than twice its sigma.
#[test]
fn a_slow_sensor_adapts_in_its_own_samples() {
    let configured = SMatrix::<f64, 3, 3>::identity() * 0.08f64.powi(2);
    let fm = Adaptation::FadingMemory(FadingMemory {
        warmup_updates: 0,
        ..FadingMemory::default()
    });
    let mut filter = at_rest(fm);
    let mut quick = Sensor::new(Position, configured, Gate::Off).unwrap();
    let mut slow = Sensor::new(Position, configured, Gate::Off).unwrap();
    let mut rng = Normal(11);
    let mut z = || Vector3::new(rng.sample(), rng.sample(), rng.sample()) * 0.02;
    let sigma = |s: &Sensor<Position, 3, 3>| (s.noise().trace() / 3.0).sqrt();
    let mut quick_at_60 = 0.0;
    for k in 1..=1200 {
        filter.predict(&SVector::zeros(), DT).unwrap();
        filter.update(&mut quick, &z()).unwrap();
        if k % 20 == 0 {
            filter.update(&mut slow, &z()).unwrap();
        }
        if k == 60 {
            quick_at_60 = sigma(&quick);
        }
    }
    let slow_at_60 = sigma(&slow);
    assert!(
        (slow_at_60 / quick_at_60 - 1.0).abs() < 0.05,
        "{slow_at_60} {quick_at_60}"
    );
    assert!(slow_at_60 < 0.03, "{slow_at_60}");
}
