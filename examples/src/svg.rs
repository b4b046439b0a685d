//! Line and scatter charts as SVG, drawn by `plotters` (its SVG backend
//! needs no system fonts: text goes into the file as text). What is ours:
//! the axis ranges (5 % margins, a zero baseline for values that are never
//! negative, equal scales for maps), dashes after the first labelled series
//! so that coinciding ones all show, and a series without a label drawn as
//! the one before it (the other half of a pair of limits).

use std::path::Path;

use landing::Phase;
use landing_sim::{LogRow, SimResult};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// One named series of (x, y) points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Colour, by its CSS name (see [`rgb`]).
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

/// Width and height of a chart, px.
const SIZE: (u32, u32) = (720, 440);

/// Dash patterns (dash, gap, px), one per labelled series in turn;
/// `None` is solid.
const DASHES: [Option<(u32, u32)>; 4] = [None, Some((7, 4)), Some((2, 3)), Some((12, 4))];

/// The CSS colours the examples use; anything else is drawn gray.
pub fn rgb(name: &str) -> RGBColor {
    match name {
        "black" => RGBColor(0, 0, 0),
        "steelblue" => RGBColor(70, 130, 180),
        "lightsteelblue" => RGBColor(176, 196, 222),
        "navy" => RGBColor(0, 0, 128),
        "crimson" => RGBColor(220, 20, 60),
        "red" => RGBColor(255, 0, 0),
        "lightpink" => RGBColor(255, 182, 193),
        "seagreen" => RGBColor(46, 139, 87),
        "palegreen" => RGBColor(152, 251, 152),
        "darkorange" => RGBColor(255, 140, 0),
        "goldenrod" => RGBColor(218, 165, 32),
        "darkred" => RGBColor(139, 0, 0),
        "purple" => RGBColor(128, 0, 128),
        _ => RGBColor(128, 128, 128),
    }
}

/// `[lo, hi]` with a margin of 5 %, but not across zero: an error that is
/// never negative reads best from a zero baseline.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let d = (hi - lo).max(1e-9) * 0.05;
    let low = if lo >= 0.0 { (lo - d).max(0.0) } else { lo - d };
    (low, hi + d)
}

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

    /// The axis ranges `(x, y)` the chart is drawn on.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let finite = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in finite {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let (x, y) = (padded(x0, x1), padded(y0, y1));
        if !self.equal_axes {
            return (x, y);
        }
        // The plot area's aspect, less the label areas.
        let (pw, ph) = (f64::from(SIZE.0) - 110.0, f64::from(SIZE.1) - 110.0);
        let scale = ((x.1 - x.0) / pw).max((y.1 - y.0) / ph);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        (
            (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw),
            (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph),
        )
    }

    /// Renders the chart as an SVG document.
    pub fn render(&self) -> Result<String, Box<dyn std::error::Error>> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            root.fill(&WHITE)?;
            let ((x0, x1), (y0, y1)) = self.ranges();
            let mut chart = ChartBuilder::on(&root)
                .caption(&self.title, ("sans-serif", 17))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            let (fx, fy) = (tick_label(x1 - x0), tick_label(y1 - y0));
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_labels(6)
                .y_labels(6)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .draw()?;
            let mut style = 0;
            for (k, s) in self.series.iter().enumerate() {
                if k > 0 && !s.label.is_empty() {
                    style += 1;
                }
                draw(&mut chart, s, DASHES[style % DASHES.len()])?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(RGBColor(200, 200, 200))
                .draw()?;
            root.present()?;
        }
        Ok(svg)
    }

    /// Writes the chart to `path`, creating its directory.
    pub fn save(&self, path: impl AsRef<Path>) -> std::io::Result<()> {
        let path = path.as_ref();
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let svg = self
            .render()
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        std::fs::write(path, svg)
    }
}

/// Tick labels with the decimals a range of `range` needs (about six
/// ticks), and no "-0".
fn tick_label(range: f64) -> impl Fn(&f64) -> String {
    let step = range.max(1e-12) / 4.0;
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    move |v: &f64| {
        let v = if v.abs() < 0.5 * step { 0.0 } else { *v };
        format!("{v:.decimals$}")
    }
}

type Plot<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One series, solid or dashed, with its legend entry if it has a label.
fn draw<'a, 'b: 'a>(
    chart: &mut Plot<'a, 'b>,
    s: &Series,
    dash: Option<(u32, u32)>,
) -> Result<(), Box<dyn std::error::Error>> {
    let color = rgb(s.color);
    let points = s
        .points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let line = color.stroke_width(2);
    let anno = if s.scatter {
        chart.draw_series(points.map(|p| Circle::new(p, 3, color.mix(0.7).filled())))?
    } else if let Some((dash, gap)) = dash {
        chart.draw_series(DashedLineSeries::new(points, dash, gap, line))?
    } else {
        chart.draw_series(LineSeries::new(points, line))?
    };
    if !s.label.is_empty() {
        let scatter = s.scatter;
        anno.label(s.label.as_str())
            .legend(move |(x, y)| -> DynElement<'static, _, _> {
                let ends = vec![(x, y), (x + 18, y)];
                match dash {
                    _ if scatter => Circle::new((x + 7, y), 3, color.filled()).into_dyn(),
                    Some((d, g)) => {
                        DashedPathElement::new(ends, d, g, color.stroke_width(2)).into_dyn()
                    }
                    None => PathElement::new(ends, color.stroke_width(2)).into_dyn(),
                }
            });
    }
    Ok(())
}

/// The colour a phase is drawn in.
pub fn phase_color(p: Phase) -> &'static str {
    match p {
        Phase::Settle | Phase::Approach => "gray",
        Phase::Track => "steelblue",
        Phase::Descend => "crimson",
        Phase::Touchdown | Phase::Landed | Phase::MotorsOff => "black",
        Phase::GoAround => "darkorange",
        Phase::Hold => "purple",
        Phase::TakeOff => "seagreen",
        _ => "gray",
    }
}

/// `f(row)` as one line series per phase segment, so that the phases show.
pub fn by_phase(r: &SimResult, label: &str, f: impl Fn(&LogRow) -> (f64, f64)) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    let mut current: Option<Phase> = None;
    for row in &r.log {
        let p = row.output.phase;
        if current != Some(p) {
            // Start each segment at the previous one's end, so the line is unbroken.
            let joint = out.last().and_then(|s| s.points.last().copied());
            out.push(Series::line(
                &format!("{label} ({p:?})"),
                phase_color(p),
                joint.into_iter().collect(),
            ));
            current = Some(p);
        }
        if let Some(s) = out.last_mut() {
            s.points.push(f(row));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_never_negative_series_starts_at_zero_and_a_signed_one_does_not() {
        let mut c = Chart::new("t", "x", "y");
        c.series
            .push(Series::line("a", "red", vec![(0.0, 0.002), (1.0, 0.1)]));
        let ((x0, _), (y0, y1)) = c.ranges();
        assert_eq!((x0, y0), (0.0, 0.0));
        assert!((y1 - (0.1 + 0.05 * 0.098)).abs() < 1e-12);
        c.series.push(Series::line("b", "red", vec![(0.0, -0.1)]));
        assert!(c.ranges().1.0 < -0.1);
        let svg = c.render().unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains(">\na\n</text>"),
            "{svg}"
        );
    }

    #[test]
    fn tick_labels_have_the_decimals_their_range_needs_and_no_minus_zero() {
        let f = tick_label(0.5);
        assert_eq!(f(&-1e-17), "0.0");
        assert_eq!(f(&0.25), "0.2"); // one decimal for steps of about 0.08
        assert_eq!(tick_label(2000.0)(&400.0), "400");
        assert_eq!(tick_label(0.05)(&0.012), "0.01");
    }

    #[test]
    fn equal_axes_give_both_axes_one_scale() {
        let mut c = Chart::new("t", "x", "y");
        c.equal_axes = true;
        c.series.push(Series::scatter(
            "p",
            "steelblue",
            vec![(-0.25, -0.1), (0.25, 0.1)],
        ));
        let ((x0, x1), (y0, y1)) = c.ranges();
        let (pw, ph) = (f64::from(SIZE.0) - 110.0, f64::from(SIZE.1) - 110.0);
        assert!(((x1 - x0) / pw - (y1 - y0) / ph).abs() < 1e-12);
        assert!(x0 <= -0.25 && x1 >= 0.25 && y0 <= -0.1 && y1 >= 0.1);
    }
}
