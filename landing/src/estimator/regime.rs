//! Which regime the platform moves in: holding its course (a straight line
//! or a steady turn) or manoeuvring, judged from its position samples.
//!
//! A two-model interacting multiple model (Blom and Bar-Shalom, 1988) on the
//! horizontal position: a steady platform (the acceleration turning with
//! the velocity, [`steered_step`], under a quiet white jerk) and a
//! manoeuvring one (constant acceleration under a strong white jerk), each
//! an extended Kalman filter on position, velocity and acceleration. Its
//! one output is the probability of the steady model, with which the joint
//! filter blends its platform step and process noise: a filter of either
//! model alone trails the other's motions (a constant-acceleration filter
//! quiet enough for a straight line trails a circle by a tenth of its
//! speed; a turning one overshoots the reversals of a figure-eight).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3};

use super::PlatformEstimate;
use super::model::steered_step;

/// Horizontal position, velocity and acceleration.
type State6 = SVector<f64, 6>;
type Cov6 = SMatrix<f64, 6, 6>;

/// The settings of a [`RegimeDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RegimeSettings {
    /// White-jerk sigma of the steady model, m/s^3.
    pub steady_jerk_sigma_mps3: f64,
    /// White-jerk sigma of the manoeuvring model, m/s^3.
    pub manoeuvre_jerk_sigma_mps3: f64,
    /// Rate at which the platform changes regime, 1/s.
    pub switch_rate_hz: f64,
    /// Initial velocity sigma, m/s.
    pub initial_velocity_sigma_mps: f64,
    /// Initial acceleration sigma, m/s^2.
    pub initial_acceleration_sigma_mps2: f64,
}

/// The two-model filter; allocation-free.
#[derive(Debug, Clone)]
pub(crate) struct RegimeDetector {
    settings: RegimeSettings,
    /// Manoeuvring (0) and steady (1): mean and covariance.
    models: [(State6, Cov6); 2],
    probability: [f64; 2],
    /// Time of the last sample, s (none before the first).
    time_s: Option<f64>,
}

/// The steady model's prior probability.
const PRIOR_STEADY: f64 = 0.5;

impl RegimeDetector {
    pub(crate) fn new(settings: RegimeSettings) -> Self {
        Self {
            settings,
            models: [(State6::zeros(), Cov6::identity()); 2],
            probability: [1.0 - PRIOR_STEADY, PRIOR_STEADY],
            time_s: None,
        }
    }

    /// The probability that the platform holds its course.
    pub(crate) fn steady_probability(&self) -> f64 {
        self.probability[1]
    }

    /// Takes the horizontal position `z_m` sampled at `time_s` under noise
    /// covariance `r`. A sample not later than the last is ignored; a step
    /// that turns non-finite restarts the detector at the sample.
    pub(crate) fn observe(&mut self, time_s: f64, z_m: &Vector2<f64>, r: &Matrix2<f64>) {
        let Some(last_s) = self.time_s else {
            if z_m.iter().chain(r.iter()).all(|v| v.is_finite()) {
                self.start(time_s, z_m, r);
            }
            return;
        };
        let dt = time_s - last_s;
        if !(dt > 0.0 && z_m.iter().chain(r.iter()).all(|v| v.is_finite())) {
            return;
        }
        let mixed = self.mixed(dt);
        let mut log_likelihood = [0.0; 2];
        for (j, (x0, p0)) in mixed.iter().enumerate() {
            let (x, p) = self.predict(j, x0, p0, dt);
            let (x, p, l) = update(&x, &p, z_m, r);
            self.models[j] = (x, p);
            log_likelihood[j] = l;
        }
        let top = log_likelihood[0].max(log_likelihood[1]);
        let c = self.predicted(dt);
        let w = [0, 1].map(|j| c[j] * (log_likelihood[j] - top).exp());
        let total = w[0] + w[1];
        let finite = self
            .models
            .iter()
            .all(|(x, p)| x.iter().chain(p.iter()).all(|v| v.is_finite()));
        if !(finite && total > 0.0 && total.is_finite()) {
            return self.start(time_s, z_m, r);
        }
        self.probability = [w[0] / total, w[1] / total];
        self.time_s = Some(time_s);
    }

    fn start(&mut self, time_s: f64, z_m: &Vector2<f64>, r: &Matrix2<f64>) {
        let s = &self.settings;
        let mut p = Cov6::zeros();
        p.fixed_view_mut::<2, 2>(0, 0).copy_from(r);
        for i in 2..4 {
            p[(i, i)] = s.initial_velocity_sigma_mps.powi(2);
            p[(i + 2, i + 2)] = s.initial_acceleration_sigma_mps2.powi(2);
        }
        let mut x = State6::zeros();
        x.fixed_rows_mut::<2>(0).copy_from(z_m);
        self.models = [(x, p); 2];
        self.probability = [1.0 - PRIOR_STEADY, PRIOR_STEADY];
        self.time_s = Some(time_s);
    }

    /// The chance over `dt` that a platform in regime `i` is in regime `j`.
    fn transition(&self, dt: f64) -> [[f64; 2]; 2] {
        let leave = 1.0 - (-self.settings.switch_rate_hz * dt).exp();
        [[1.0 - leave, leave], [leave, 1.0 - leave]]
    }

    /// The regime probabilities a step of `dt` later, before the sample.
    fn predicted(&self, dt: f64) -> [f64; 2] {
        let t = self.transition(dt);
        let [m, s] = self.probability;
        [0, 1].map(|j| m * t[0][j] + s * t[1][j])
    }

    /// Each model's start for the step: the estimates mixed by the chance
    /// that the platform was in each regime given that it is in this one.
    fn mixed(&self, dt: f64) -> [(State6, Cov6); 2] {
        let t = self.transition(dt);
        let c = self.predicted(dt);
        [0, 1].map(|j| {
            let w = [0, 1].map(|i| t[i][j] * self.probability[i] / c[j].max(f64::MIN_POSITIVE));
            let x = self.models[0].0 * w[0] + self.models[1].0 * w[1];
            let mut p = Cov6::zeros();
            for (i, (xi, pi)) in self.models.iter().enumerate() {
                let d = xi - x;
                p += (pi + d * d.transpose()) * w[i];
            }
            (x, p)
        })
    }

    /// Model `j`'s prediction over `dt`: its step, its Jacobian by central
    /// differences, its white jerk.
    fn predict(&self, j: usize, x: &State6, p: &Cov6, dt: f64) -> (State6, Cov6) {
        let steady = j as f64;
        let step = |x: &State6| flat(&steered_step(&estimate(x), dt, steady));
        const STEP: f64 = 1e-6;
        let mut f = Cov6::zeros();
        for i in 0..6 {
            let mut h = State6::zeros();
            h[i] = STEP;
            f.set_column(i, &((step(&(x + h)) - step(&(x - h))) / (2.0 * STEP)));
        }
        let sigma = if j == 1 {
            self.settings.steady_jerk_sigma_mps3
        } else {
            self.settings.manoeuvre_jerk_sigma_mps3
        };
        // Piecewise-constant white jerk on each axis's chain p <- v <- a.
        let g = [dt.powi(3) / 6.0, dt * dt / 2.0, dt];
        let mut q = Cov6::zeros();
        for axis in 0..2 {
            for (a, ga) in g.iter().enumerate() {
                for (b, gb) in g.iter().enumerate() {
                    q[(2 * a + axis, 2 * b + axis)] = sigma * sigma * ga * gb;
                }
            }
        }
        (step(x), f * p * f.transpose() + q)
    }
}

/// The correction by a position sample, and its log-likelihood (less the
/// constant).
fn update(x: &State6, p: &Cov6, z: &Vector2<f64>, r: &Matrix2<f64>) -> (State6, Cov6, f64) {
    let y = z - x.fixed_rows::<2>(0);
    let s = p.fixed_view::<2, 2>(0, 0) + r;
    let Some(s_inv) = s.try_inverse() else {
        return (*x, *p, f64::NAN);
    };
    let k = p.fixed_columns::<2>(0) * s_inv;
    let x = x + k * y;
    let p = p - k * p.fixed_rows::<2>(0);
    let p = (p + p.transpose()) * 0.5;
    let l = -0.5 * (y.dot(&(s_inv * y)) + s.determinant().ln());
    (x, p, l)
}

fn estimate(x: &State6) -> PlatformEstimate {
    PlatformEstimate {
        position_m: Vector3::new(x[0], x[1], 0.0),
        velocity_mps: Vector3::new(x[2], x[3], 0.0),
        acceleration_mps2: Vector3::new(x[4], x[5], 0.0),
        ..PlatformEstimate::default()
    }
}

fn flat(e: &PlatformEstimate) -> State6 {
    State6::from([
        e.position_m[0],
        e.position_m[1],
        e.velocity_mps[0],
        e.velocity_mps[1],
        e.acceleration_mps2[0],
        e.acceleration_mps2[1],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit normal deviates from a fixed linear congruential sequence
    /// (Box-Muller): the same draws every run.
    struct Draws(u64);

    impl Draws {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn normal(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    fn detector() -> RegimeDetector {
        RegimeDetector::new(RegimeSettings {
            steady_jerk_sigma_mps3: 2.0,
            manoeuvre_jerk_sigma_mps3: 4.0,
            switch_rate_hz: 0.1,
            initial_velocity_sigma_mps: 1.0,
            initial_acceleration_sigma_mps2: 1.0,
        })
    }

    /// Feeds `path` (position at a time) from `from_s` to `to_s` at 100 Hz
    /// under 0.07 m of noise; the mean steady probability over the last
    /// `judged_s`.
    fn fly(
        d: &mut RegimeDetector,
        draws: &mut Draws,
        path: impl Fn(f64) -> Vector2<f64>,
        (from_s, to_s, judged_s): (f64, f64, f64),
    ) -> f64 {
        let r = Matrix2::identity() * 0.07 * 0.07;
        let (mut sum, mut n) = (0.0, 0);
        let steps = ((to_s - from_s) / 0.01).round() as usize;
        for k in 1..=steps {
            let t = from_s + k as f64 * 0.01;
            let noise = Vector2::new(draws.normal(), draws.normal()) * 0.07;
            d.observe(t, &(path(t) + noise), &r);
            if t > to_s - judged_s {
                sum += d.steady_probability();
                n += 1;
            }
        }
        sum / n as f64
    }

    #[test]
    fn a_held_course_is_steady_and_a_slalom_is_a_manoeuvre() {
        let mut d = detector();
        let mut draws = Draws(7);
        // A steady turn: 1.4 m/s on a 2.1 m circle.
        let circle = |t: f64| Vector2::new(2.1 * (t / 1.5).sin(), 2.1 * (1.0 - (t / 1.5).cos()));
        let steady = fly(&mut d, &mut draws, circle, (0.0, 20.0, 10.0));
        assert!(steady > 0.8, "circle: {steady}");
        // Then a slalom: the lateral acceleration (1.5 m/s^2) reversing
        // every second, the jerk the steady model does not expect.
        let slalom = |t: f64| {
            let phase = std::f64::consts::PI * t;
            Vector2::new(
                t,
                1.5 / (std::f64::consts::PI * std::f64::consts::PI) * -phase.sin(),
            )
        };
        let mut d = detector();
        let manoeuvre = fly(&mut d, &mut draws, slalom, (0.0, 20.0, 10.0));
        assert!(manoeuvre < 0.3, "slalom: {manoeuvre}");
    }

    #[test]
    fn old_and_non_finite_samples_change_nothing() {
        let mut d = detector();
        let r = Matrix2::identity() * 0.01;
        d.observe(0.0, &Vector2::new(1.0, 2.0), &r);
        d.observe(0.01, &Vector2::new(1.01, 2.0), &r);
        let before = (d.models, d.probability, d.time_s);
        d.observe(0.01, &Vector2::new(5.0, 5.0), &r);
        d.observe(0.005, &Vector2::new(5.0, 5.0), &r);
        d.observe(0.02, &Vector2::new(f64::NAN, 2.0), &r);
        d.observe(0.02, &Vector2::new(1.02, 2.0), &(r * f64::INFINITY));
        assert_eq!(before, (d.models, d.probability, d.time_s));
    }
}
