//! The summary statistics the examples print.

/// Mean (0 for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Largest value (0 for an empty slice; the figures are magnitudes).
pub fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(0.0, f64::max)
}

/// The `p` quantile of an ascending `sorted` slice, nearest rank (NaN when empty).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize]
}
