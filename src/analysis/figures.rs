//! Figures as PNG and SVG (plotters, with the DejaVu Sans font shipped in `assets/fonts/`, so no
//! system font library is needed). ab_glyph cannot rotate text, so the y-axis title is written
//! horizontally above the axis instead of along it.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// One curve of a plot.
#[derive(Debug, Clone, Default)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a line.
    pub markers: bool,
    /// Optional ± error bar half-widths, one per point.
    pub error: Option<Vec<f64>>,
    /// Palette index ([`BLUE`], [`RED`], …); `None`: the curve's position in the plot.
    pub color: Option<usize>,
}

/// Palette index of the paper's θ = 90° colour.
pub const BLUE: usize = 0;

/// Palette index of the paper's θ = 20° colour.
pub const RED: usize = 1;

/// A plot: title, axis titles with units, curves.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Title.
    pub title: String,
    /// x-axis title with units.
    pub x_label: String,
    /// y-axis title with units.
    pub y_label: String,
    /// Curves.
    pub curves: Vec<Curve>,
    /// Fixed y range (e.g. [0, 1] for a CDF); `None`: fitted to the data.
    pub y_range: Option<(f64, f64)>,
}

fn register_font() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        let font: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, font);
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &Plot) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = range(
        plot.curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0)),
    );
    let (y0, y1) = range(plot.curves.iter().flat_map(|c| {
        c.points.iter().enumerate().flat_map(move |(k, p)| {
            let err = c.error.as_ref().map_or(0.0, |v| v[k]);
            [p.1 - err, p.1 + err]
        })
    }));
    // Headroom for the legend in the upper left, a row per curve, so it hides no point.
    let (y0, y1) = match plot.y_range {
        Some(r) => r,
        None => (y0, y1 + 0.08 * (plot.curves.len() as f64 + 1.0) * (y1 - y0)),
    };
    let (top, body) = root.split_vertically(30);
    top.draw(&Text::new(
        plot.y_label.clone(),
        (10, 8),
        ("sans-serif", 16).into_font(),
    ))
    .map_err(e)?;
    let mut chart = ChartBuilder::on(&body)
        .caption(&plot.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (k, c) in plot.curves.iter().enumerate() {
        let color = COLORS[c.color.unwrap_or(k) % COLORS.len()];
        if let Some(err) = &c.error {
            chart
                .draw_series(c.points.iter().zip(err).map(|(&(x, y), &d)| {
                    PathElement::new(vec![(x, y - d), (x, y + d)], color.stroke_width(2))
                }))
                .map_err(e)?;
        }
        let anno = if c.markers {
            chart
                .draw_series(c.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(e)?
        } else {
            chart
                .draw_series(LineSeries::new(c.points.clone(), color.stroke_width(2)))
                .map_err(e)?
        };
        anno.label(c.label.clone()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
        });
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`.
pub fn save(plot: &Plot, stem: &Path) -> anyhow::Result<()> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw(
        BitMapBackend::new(&png, (900, 600)).into_drawing_area(),
        plot,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))?;
    draw(SVGBackend::new(&svg, (900, 600)).into_drawing_area(), plot)
        .map_err(|e| anyhow::anyhow!("{}: {e}", svg.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_non_blank_png_and_an_svg() {
        let dir = std::env::temp_dir().join(format!("tangle-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let plot = Plot {
            title: "test".into(),
            x_label: "u/L".into(),
            y_label: "F (N)".into(),
            curves: vec![Curve {
                label: "a".into(),
                points: vec![(0.0, 0.0), (1.0, 2.0)],
                markers: false,
                ..Curve::default()
            }],
            y_range: None,
        };
        save(&plot, &dir.join("t")).unwrap();
        let png = std::fs::read(dir.join("t.png")).unwrap();
        assert!(png.starts_with(&[0x89, b'P', b'N', b'G']) && png.len() > 5000);
        let svg = std::fs::read_to_string(dir.join("t.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("u/L"));
    }
}
