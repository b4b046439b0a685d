//! The rotors' first-order lag: what they produce follows what they are
//! commanded with one time constant.

use nalgebra::Vector4;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

/// `y' = (u - y) / tau`, solved exactly for a command held over an
/// interval. Works on rotor thrusts and on wrenches alike (the map between
/// them is linear). A time constant of zero (or less) follows at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLag {
    /// Time constant, s.
    pub time_constant_s: f64,
}

impl MotorLag {
    /// The lag of time constant `time_constant_s`.
    pub fn new(time_constant_s: f64) -> Self {
        Self { time_constant_s }
    }

    /// The fraction of the step from `y` to `u` covered in `dt_s`:
    /// `1 - exp(-dt / tau)` (1 without lag).
    pub fn blend(&self, dt_s: f64) -> f64 {
        if self.time_constant_s <= 0.0 {
            return 1.0;
        }
        1.0 - (-dt_s / self.time_constant_s).exp()
    }

    /// What `produced` becomes after `dt_s` with `commanded` held.
    pub fn advance(
        &self,
        produced: &Vector4<f64>,
        commanded: &Vector4<f64>,
        dt_s: f64,
    ) -> Vector4<f64> {
        produced + (commanded - produced) * self.blend(dt_s)
    }

    /// The mean of the output over `dt_s` with `commanded` held (what a
    /// prediction over the interval integrates), and its value at the end.
    pub fn mean_and_end(
        &self,
        produced: &Vector4<f64>,
        commanded: &Vector4<f64>,
        dt_s: f64,
    ) -> (Vector4<f64>, Vector4<f64>) {
        let tau = self.time_constant_s;
        let (from, to) = (produced, commanded);
        if tau <= 0.0 {
            return (*to, *to);
        }
        let decay = (-dt_s / tau).exp();
        let mean = to + (from - to) * (tau / dt_s * (1.0 - decay));
        (mean, to + (from - to) * decay)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_lag_solves_its_differential_equation() {
        let lag = MotorLag::new(0.05);
        let (y0, u) = (Vector4::repeat(1.0), Vector4::new(3.0, 1.0, -1.0, 2.0));
        // Ten small steps of the exact solution are one large one.
        let mut y = y0;
        for _ in 0..10 {
            y = lag.advance(&y, &u, 0.003);
        }
        assert_relative_eq!(y, lag.advance(&y0, &u, 0.03), epsilon = 1e-12);
        let (mean, end) = lag.mean_and_end(&y0, &u, 0.03);
        assert_relative_eq!(end, y, epsilon = 1e-12);
        // The mean is the integral of the exact solution over the interval
        // (midpoint rule on 10 000 slices: error ~1e-9).
        let n = 10_000;
        let integral = (0..n)
            .map(|i| lag.advance(&y0, &u, 0.03 * (i as f64 + 0.5) / n as f64))
            .fold(Vector4::zeros(), |a, b| a + b)
            / n as f64;
        assert_relative_eq!(mean, integral, epsilon = 1e-8);
        // Without lag the output is the command.
        let none = MotorLag::new(0.0);
        assert_eq!(none.mean_and_end(&y0, &u, 0.01), (u, u));
        assert_eq!(none.advance(&y0, &u, 0.01), y0 + (u - y0));
    }
}
