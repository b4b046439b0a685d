//! A minimal SVG chart: line series and scatter points on linear axes.

use std::fmt::Write as _;
use std::path::Path;

/// One named series of (x, y) points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// CSS colour.
    pub color: &'static str,
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a polyline.
    pub scatter: bool,
}

impl Series {
    /// A polyline series.
    pub fn line(label: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            points,
            scatter: false,
        }
    }

    /// A marker series.
    pub fn scatter(label: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            points,
            scatter: true,
        }
    }
}

/// A chart with a title and axis labels.
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Force equal scales on both axes (for maps of positions).
    pub equal_axes: bool,
}

const W: f64 = 720.0;
const H: f64 = 440.0;
const MARGIN: f64 = 60.0;

impl Chart {
    /// A new empty chart.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_axes: false,
        }
    }

    /// Renders the chart as an SVG document.
    pub fn render(&self) -> String {
        let pts = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        // A margin of 5 %, but not across zero: an error that is never
        // negative reads best from a zero baseline.
        let pad = |a: f64, b: f64| {
            let d = (b - a).max(1e-9) * 0.05;
            let low = if a >= 0.0 { (a - d).max(0.0) } else { a - d };
            (low, b + d)
        };
        (x0, x1) = pad(x0, x1);
        (y0, y1) = pad(y0, y1);
        let (pw, ph) = (W - 2.0 * MARGIN, H - 2.0 * MARGIN);
        if self.equal_axes {
            let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
            (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
        }
        let sx = |x: f64| MARGIN + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| H - MARGIN - (y - y0) / (y1 - y0) * ph;
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            out,
            r#"<rect x="{MARGIN}" y="{MARGIN}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        for xv in ticks(x0, x1) {
            let px = sx(xv);
            let _ = writeln!(
                out,
                r##"<line x1="{px:.1}" y1="{MARGIN}" x2="{px:.1}" y2="{:.1}" stroke="#ddd"/><text x="{px:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                H - MARGIN,
                H - MARGIN + 16.0,
                tick(xv, x1 - x0)
            );
        }
        for yv in ticks(y0, y1) {
            let py = sy(yv);
            let _ = writeln!(
                out,
                r##"<line x1="{MARGIN}" y1="{py:.1}" x2="{:.1}" y2="{py:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                W - MARGIN,
                MARGIN - 6.0,
                py + 4.0,
                tick(yv, y1 - y0)
            );
        }
        // The legend on a light backing, so that data under it shows
        // through without hiding the labels.
        let widest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0);
        let legend_w = 28.0 + 6.5 * widest as f64;
        let legend_x = W - MARGIN - legend_w - 4.0;
        let _ = writeln!(
            out,
            r#"<rect x="{legend_x:.1}" y="{:.1}" width="{legend_w:.1}" height="{:.1}" fill="white" fill-opacity="0.8"/>"#,
            MARGIN + 2.0,
            16.0 * self.series.iter().filter(|s| !s.label.is_empty()).count() as f64 + 4.0
        );
        // A series without a label continues the one before it (the
        // other half of a pair of limits): same dashes, no legend row.
        let (mut row, mut style) = (0usize, 0usize);
        for (k, s) in self.series.iter().enumerate() {
            if k > 0 && !s.label.is_empty() {
                style += 1;
            }
            let finite = s
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite());
            if s.scatter {
                for &(x, y) in finite {
                    let _ = writeln!(
                        out,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{}" fill-opacity="0.7"/>"#,
                        sx(x),
                        sy(y),
                        s.color
                    );
                }
            } else {
                let path: Vec<String> = finite
                    .map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y)))
                    .collect();
                // Dashed after the first, so that series that coincide
                // all show.
                let _ = writeln!(
                    out,
                    r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.6" stroke-dasharray="{}"/>"#,
                    path.join(" "),
                    s.color,
                    DASHES[style % DASHES.len()]
                );
            }
            if s.label.is_empty() {
                continue;
            }
            let ly = MARGIN + 14.0 + 16.0 * row as f64;
            row += 1;
            let (mx, my) = (legend_x + 6.0, ly - 4.0);
            let _ = if s.scatter {
                writeln!(
                    out,
                    r#"<circle cx="{:.1}" cy="{my:.1}" r="3" fill="{}"/>"#,
                    mx + 7.0,
                    s.color
                )
            } else {
                writeln!(
                    out,
                    r#"<line x1="{mx:.1}" y1="{my:.1}" x2="{:.1}" y2="{my:.1}" stroke="{}" stroke-width="2.5" stroke-dasharray="{}"/>"#,
                    mx + 14.0,
                    s.color,
                    DASHES[style % DASHES.len()]
                )
            };
            let _ = writeln!(
                out,
                r#"<text x="{:.1}" y="{ly:.1}">{}</text>"#,
                legend_x + 24.0,
                escape(&s.label)
            );
        }
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
            W / 2.0,
            escape(&self.title)
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            W / 2.0,
            H - 14.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            out,
            r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
            H / 2.0,
            H / 2.0,
            escape(&self.y_label)
        );
        out.push_str("</svg>\n");
        out
    }

    /// Writes the chart to `path`, creating its directory.
    pub fn save(&self, path: impl AsRef<Path>) -> std::io::Result<()> {
        let path = path.as_ref();
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(path, self.render())
    }
}

/// Line dash patterns, one per labelled series in turn ("none": solid).
const DASHES: [&str; 4] = ["none", "7 4", "2 3", "10 3 2 3"];

/// Round tick values (steps of 1, 2 or 5 times a power of ten, about five
/// of them) inside `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    let step = tick_step(hi - lo);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(move |i| i as f64 * step)
}

fn tick_step(range: f64) -> f64 {
    let raw = range.max(1e-12) / 5.0;
    let power = 10f64.powf(raw.log10().floor());
    let m = raw / power;
    power
        * if m < 1.5 {
            1.0
        } else if m < 3.5 {
            2.0
        } else if m < 7.5 {
            5.0
        } else {
            10.0
        }
}

/// A tick label with as many decimals as the step needs.
fn tick(v: f64, range: f64) -> String {
    let decimals = (-tick_step(range).log10().floor()).max(0.0) as usize;
    // -0 prints as "-0.0".
    let v = if v.abs() < 1e-12 { 0.0 } else { v };
    format!("{v:.decimals$}")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        let t: Vec<f64> = ticks(-0.516, 0.516).collect();
        assert_eq!(t.len(), 5);
        for (v, want) in t.iter().zip([-0.4, -0.2, 0.0, 0.2, 0.4]) {
            approx::assert_abs_diff_eq!(*v, want, epsilon = 1e-12);
        }
        let t: Vec<f64> = ticks(1.62, 10.07).collect();
        assert_eq!(t, [2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(tick(0.2, 1.032), "0.2");
        assert_eq!(tick(-1e-17, 1.032), "0.0");
        assert_eq!(tick(400.0, 2000.0), "400");
    }

    #[test]
    fn a_never_negative_series_starts_at_zero() {
        let mut c = Chart::new("t", "x", "y");
        c.series
            .push(Series::line("a", "red", vec![(0.0, 0.002), (1.0, 0.1)]));
        let svg = c.render();
        assert!(svg.contains(">0.00</text>"), "{svg}");
        assert!(!svg.contains(">-0."), "{svg}");
    }
}
