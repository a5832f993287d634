//! The performance-profile figure of `bench-suite compare` (rliable's
//! `plot_performance_profiles`): per run folder, the share of run x task scores
//! above `tau` against `tau`, with its 95% stratified bootstrap band shaded.
//!
//! Drawn once on an RGB bitmap (returned as PNG bytes) and once as SVG text,
//! from the same drawing code; never touches the file system. Lines use the
//! Okabe-Ito palette (colour-blind safe) in input order. Text uses the bundled
//! DejaVu Sans, registered as `"sans-serif"` (the machine has no system fonts;
//! the SVG names the same family).

use crate::compare::Comparison;
use anyhow::{anyhow, ensure, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::OnceLock;

/// Okabe-Ito colours, in the order inputs get them (yellow last: it is the
/// hardest to see on white).
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(230, 159, 0),   // orange
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

const FONT: &str = "sans-serif";
/// Figure size in pixels (PNG) and user units (SVG).
const SIZE: (u32, u32) = (900, 560);
const BAND_ALPHA: f64 = 0.2;

fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    ensure!(ok, "the bundled DejaVu Sans font could not be loaded");
    Ok(())
}

/// The profiles figure as (PNG bytes, SVG text).
pub fn profiles(c: &Comparison) -> Result<(Vec<u8>, String)> {
    ensure!(!c.profiles.is_empty(), "no profile to draw");
    ensure!(
        c.profiles.len() <= OKABE_ITO.len(),
        "{} profiles, more than the {} colours",
        c.profiles.len(),
        OKABE_ITO.len()
    );
    ensure_font()?;
    let (w, h) = SIZE;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, c)?;
        root.present()
            .map_err(|e| anyhow!("drawing the figure: {e}"))?;
    }
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
        .context("encoding the figure as PNG")?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, c)?;
        root.present()
            .map_err(|e| anyhow!("drawing the figure: {e}"))?;
    }
    Ok((png, svg))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Comparison) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let title = format!(
        "Performance profiles over {} test set{} ({})",
        c.sets.len(),
        if c.sets.len() == 1 { "" } else { "s" },
        c.sets.join(", ")
    );
    let caption = format!(
        "bands: {:.0}% stratified bootstrap intervals ({} resamples, seed {})",
        c.confidence * 100.0,
        c.reps,
        c.seed
    );
    let (top, rest) = root.split_vertically(62);
    top.draw(&Text::new(
        title,
        (20, 10),
        (FONT, 21).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    top.draw(&Text::new(
        caption,
        (20, 38),
        (FONT, 15).into_font().color(&RGBColor(80, 80, 80)),
    ))
    .map_err(err)?;
    let mut chart = ChartBuilder::on(&rest)
        .margin(14)
        .margin_top(4)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(0f64..1f64, 0f64..1.02f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .max_light_lines(1)
        .x_labels(11)
        .y_labels(6)
        .x_label_formatter(&|v| format!("{v:.1}"))
        .y_label_formatter(&|v| format!("{v:.1}"))
        .x_desc("success rate τ (final, per seed and test set)")
        .y_desc("fraction of runs with score > τ")
        .draw()
        .map_err(err)?;
    for (k, p) in c.profiles.iter().enumerate() {
        let colour = OKABE_ITO[k];
        let mut band: Vec<(f64, f64)> = c.taus.iter().copied().zip(p.hi.iter().copied()).collect();
        band.extend(c.taus.iter().copied().zip(p.lo.iter().copied()).rev());
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(BAND_ALPHA).filled(),
            )))
            .map_err(err)?;
    }
    for (k, p) in c.profiles.iter().enumerate() {
        let colour = OKABE_ITO[k];
        let (runs, tasks) = (c.aggregates[k].runs, c.aggregates[k].tasks);
        chart
            .draw_series(LineSeries::new(
                c.taus.iter().copied().zip(p.fraction.iter().copied()),
                colour.stroke_width(3),
            ))
            .map_err(err)?
            .label(format!("{} ({runs} runs x {tasks} tasks)", p.label))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .margin(12)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)?;
    Ok(())
}
