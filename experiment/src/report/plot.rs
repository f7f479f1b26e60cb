//! PNG learning curves like the paper's Figs. 5 to 7: for every scheme the mean across runs
//! of the windowed metric, with a shaded band of one standard error either side, the
//! threshold as a dashed line, a legend and axis labels.
//!
//! Text needs a TrueType font registered with plotters at run time: [`DEFAULT_FONT`]
//! (Debian package `fonts-dejavu-core`). A missing or unreadable font is an error, never a
//! panic; the caller may warn and go on without plots.

use std::path::Path;
use std::sync::Mutex;

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;

use super::stats::{Better, CurvePoint, MetricSpec, SchemeStats};

/// The font the plots use.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Plot size in pixels.
const SIZE: (u32, u32) = (1024, 640);

/// Line colours (Tableau 10), cycled through the schemes.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Whether a font has been registered with plotters in this process.
static FONT_REGISTERED: Mutex<bool> = Mutex::new(false);

/// Registers the TrueType font at `path` as plotters' `sans-serif`, once per process (later
/// calls succeed at once). The font bytes are kept for the life of the process.
pub fn ensure_font(path: &Path) -> Result<()> {
    let mut registered = FONT_REGISTERED
        .lock()
        .map_err(|_| anyhow!("the plot font registry is poisoned"))?;
    if *registered {
        return Ok(());
    }
    let bytes = read_font(path)?;
    // plotters keeps a `'static` reference to the font data.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
        .map_err(|_| anyhow!("{} is not a usable TrueType font", path.display()))?;
    *registered = true;
    Ok(())
}

fn read_font(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| {
        format!(
            "cannot read the plot font {} (install the Debian package fonts-dejavu-core)",
            path.display()
        )
    })
}

/// Draws the learning curves of `stats` into the PNG file `path`. The x axis counts episodes
/// (episode index + 1), the y axis is the windowed `metric`; `title` is the caption.
pub fn plot_learning_curves(
    path: &Path,
    title: &str,
    metric: &MetricSpec,
    stats: &[SchemeStats],
) -> Result<()> {
    ensure_font(Path::new(DEFAULT_FONT))?;
    draw(path, title, metric, stats).map_err(|e| anyhow!("cannot draw {}: {e}", path.display()))
}

/// The x coordinate of a curve point: the number of episodes trained.
fn x_of(p: &CurvePoint) -> f64 {
    f64::from(p.episode) + 1.0
}

/// Axis ranges covering every band and the threshold, with a margin.
fn ranges(metric: &MetricSpec, stats: &[SchemeStats]) -> (f64, f64, f64) {
    let points = stats.iter().flat_map(|s| &s.curve);
    let x_max = points.clone().map(x_of).fold(1.0, f64::max);
    let (lo, hi) = points.fold((metric.threshold, metric.threshold), |(lo, hi), p| {
        (lo.min(p.mean - p.se), hi.max(p.mean + p.se))
    });
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (x_max, lo - pad, hi + pad)
}

fn draw(
    path: &Path,
    title: &str,
    metric: &MetricSpec,
    stats: &[SchemeStats],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (x_max, y_lo, y_hi) = ranges(metric, stats);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .margin_right(40)
        .x_label_area_size(52)
        .y_label_area_size(72)
        .build_cartesian_2d(0f64..x_max, y_lo..y_hi)?;
    chart
        .configure_mesh()
        .x_desc("episodes")
        .y_desc(metric.name.as_str())
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;

    // Bands first, so that no band hides another scheme's line.
    for (i, s) in stats.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let upper = s.curve.iter().map(|p| (x_of(p), p.mean + p.se));
        let lower = s.curve.iter().rev().map(|p| (x_of(p), p.mean - p.se));
        let band: Vec<(f64, f64)> = upper.chain(lower).collect();
        chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.2).filled())))?;
    }
    for (i, s) in stats.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let line = s.curve.iter().map(|p| (x_of(p), p.mean));
        chart
            .draw_series(LineSeries::new(line, color.stroke_width(2)))?
            .label(s.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
            });
    }
    let t = metric.threshold;
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.0, t), (x_max, t)],
            10,
            6,
            BLACK.stroke_width(1),
        ))?
        .label(format!("threshold {t}"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(1)));

    // Curves rise when higher is better and fall when lower is: keep the legend out of the way.
    let position = match metric.better {
        Better::Higher => SeriesLabelPosition::LowerRight,
        Better::Lower => SeriesLabelPosition::UpperRight,
    };
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::stats::scheme_stats;

    #[test]
    fn a_missing_font_is_an_error_not_a_panic() {
        let err = read_font(Path::new("/nonexistent/NoSuchFont.ttf")).unwrap_err();
        assert!(format!("{err:#}").contains("fonts-dejavu-core"), "{err:#}");
    }

    #[test]
    fn ranges_cover_bands_and_threshold() {
        let records: Vec<_> = [0.0, 100.0, 0.0]
            .iter()
            .enumerate()
            .map(|(e, &m)| crate::report::records::tests::record("A", 0, e as u32, m))
            .collect();
        let metric = crate::report::stats::tests::higher("m", 200.0, 1);
        let stats = scheme_stats(&records, &metric, &[]).unwrap();
        let (x_max, lo, hi) = ranges(&metric, &stats);
        assert_eq!(x_max, 3.0);
        // Data 0..100 and threshold 200: span 200, 5% margin.
        assert_eq!((lo, hi), (-10.0, 210.0));
    }

    #[test]
    fn png_is_written_when_the_font_exists() {
        let dir = crate::report::tests::scratch_dir("plot");
        let path = dir.join("curves.png");
        let records: Vec<_> = (0..50)
            .flat_map(|e| {
                (0..3).map(move |run| {
                    let m = if (e + run) % 3 == 0 { 100.0 } else { 0.0 };
                    crate::report::records::tests::record("A", run, e, m)
                })
            })
            .collect();
        let metric = crate::report::stats::tests::higher("scored_goal_rate", 40.0, 10);
        let stats = scheme_stats(&records, &metric, &[]).unwrap();
        let result = plot_learning_curves(&path, "test", &metric, &stats);
        if Path::new(DEFAULT_FONT).exists() {
            result.unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert!(bytes.len() > 1000, "{} bytes", bytes.len());
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        } else {
            assert!(result.is_err());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
