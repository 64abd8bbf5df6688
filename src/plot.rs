//! PNG plots (plotters, bitmap backend). Text needs a TrueType font: DejaVu Sans from the
//! system (Debian's fonts-dejavu-core); without it the plot is drawn without text.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

/// A named polyline.
pub struct Series<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Draw markers instead of a line.
    pub markers: bool,
}

/// A vertical marker line.
pub struct Marker<'a> {
    pub label: &'a str,
    pub x: f64,
    pub color: RGBColor,
}

const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers the font once; false when none was found.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        FONT_PATHS.iter().any(|p| {
            std::fs::read(p).is_ok_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    })
}

/// Axes of a plot.
pub struct Axes<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub log: bool,
}

/// An axis value to three significant digits (integers whole), without float noise
/// (0.30000000000000004).
fn tick(v: &f64) -> String {
    if *v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Labelled and light grid values of a log axis over [lo, hi]: m 10^k for m = 1..9, labelled
/// at m = 1, 2, 5 (every m over less than a decade and a half). plotters' own log ticks can
/// fall twice at one decade (0.01 and 0.00999...), drawn as one label over another.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let all: Vec<(u32, f64)> = (k0..=k1)
        .flat_map(|k| (1..=9).map(move |m| (m, f64::from(m) * 10f64.powi(k))))
        .filter(|&(_, v)| (lo..=hi).contains(&v))
        .collect();
    let every = (hi / lo).log10() < 1.5;
    let bold = all
        .iter()
        .filter(|&&(m, _)| every || matches!(m, 1 | 2 | 5))
        .map(|&(_, v)| v)
        .collect();
    (bold, all.into_iter().map(|(_, v)| v).collect())
}

/// Draw series and markers into a PNG at `path`.
pub fn draw(path: &Path, axes: &Axes, series: &[Series], markers: &[Marker]) -> Result<(), String> {
    let text = font_ready();
    let pts = || series.iter().flat_map(|s| s.points.iter().copied());
    let finite = |v: f64| v.is_finite() && (!axes.log || v > 0.0);
    let xs: Vec<f64> = pts().map(|p| p.0).filter(|v| finite(*v)).collect();
    let ys: Vec<f64> = pts().map(|p| p.1).filter(|v| finite(*v)).collect();
    if xs.is_empty() || ys.is_empty() {
        return Err("nothing to plot".to_string());
    }
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if axes.log {
            (lo / 1.5, hi * 1.5)
        } else {
            let pad = 0.05 * (hi - lo).max(1e-9);
            (lo.min(0.0), hi + pad)
        }
    };
    let (x0, x1) = range(&xs);
    let (y0, y1) = range(&ys);
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    let e = |err: DrawingAreaErrorKind<_>| format!("{}: {err}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder
            .caption(axes.title, ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            let mut mesh = chart.configure_mesh();
            if text {
                mesh.x_desc(axes.x_label)
                    .y_desc(axes.y_label)
                    .x_label_formatter(&tick)
                    .y_label_formatter(&tick);
            } else {
                mesh.disable_x_axis().disable_y_axis();
            }
            mesh.draw().map_err(e)?;
            for s in series {
                let color = s.color;
                let points: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| finite(p.0) && finite(p.1))
                    .collect();
                let drawn = if s.markers {
                    chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
                        .map_err(e)?
                } else {
                    chart
                        .draw_series(LineSeries::new(points, color.stroke_width(2)))
                        .map_err(e)?
                };
                if text {
                    drawn.label(s.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
            }
            for m in markers {
                let color = m.color;
                // A marker past the axis would be clamped to its edge: name it, draw nothing.
                let inside = (x0..=x1).contains(&m.x);
                let line = if inside {
                    vec![(m.x, y0), (m.x, y1)]
                } else {
                    vec![]
                };
                let drawn = chart
                    .draw_series(LineSeries::new(line, color.stroke_width(1)))
                    .map_err(e)?;
                if text {
                    let label = if inside {
                        m.label.to_string()
                    } else {
                        format!("{} at {}, off the plot", m.label, tick(&m.x))
                    };
                    drawn.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y - 6), (x, y + 6)], color.stroke_width(2))
                    });
                }
            }
            if text {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(e)?;
            }
        }};
    }
    if axes.log {
        let (xb, xl) = log_ticks(x0, x1);
        let (yb, yl) = log_ticks(y0, y1);
        body!(builder
            .build_cartesian_2d(
                (x0..x1)
                    .log_scale()
                    .with_key_points(xb)
                    .with_light_points(xl),
                (y0..y1)
                    .log_scale()
                    .with_key_points(yb)
                    .with_light_points(yl),
            )
            .map_err(e)?);
    } else {
        body!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?);
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{log_ticks, tick};

    #[test]
    fn log_ticks_label_each_value_once_inside_the_range() {
        // converge.png's axes: errors over a decade and a half, wall times over one.
        for (lo, hi) in [(6e-4, 0.03), (0.07, 1.9), (2.5e-5, 2.2e-4), (1e-3, 1e3)] {
            let (bold, light) = log_ticks(lo, hi);
            let labels: Vec<String> = bold.iter().map(tick).collect();
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(unique, labels, "{lo}..{hi}");
            assert!(bold.len() >= 2, "{lo}..{hi}: {labels:?}");
            assert!(light.iter().all(|v| (lo..=hi).contains(v)));
            assert!(bold.iter().all(|v| light.contains(v)));
        }
    }

    #[test]
    fn ticks_have_three_significant_digits_and_no_float_noise() {
        let cases = [
            (0.30000000000000004, "0.3"),
            (0.00900000000001, "0.009"),
            (1.0, "1"),
            (12.5, "12.5"),
            (150.0, "150"),
            (1234.6, "1235"),
            (0.0, "0"),
            (-0.25, "-0.25"),
        ];
        for (v, want) in cases {
            assert_eq!(tick(&v), want, "{v}");
        }
    }
}
