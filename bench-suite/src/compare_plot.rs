//! The figures of `bench-suite compare`:
//!
//! * [`profiles`], the performance profiles (rliable's
//!   `plot_performance_profiles`): per run folder, the share of run x task
//!   scores above `tau` against `tau`, with its 95% stratified bootstrap band
//!   shaded;
//! * [`poi`], the probability of improvement (rliable's
//!   `plot_probability_of_improvement`): one row per pair of folders, P(X > Y)
//!   as a dot on its 95% interval, beside the line of no difference, 0.5.
//!
//! Each is drawn once on an RGB bitmap (returned as PNG bytes) and once as SVG
//! text, from the same drawing code; nothing here touches the file system.
//! Colours are the Okabe-Ito palette (colour-blind safe) in input order. Text
//! uses the bundled DejaVu Sans, registered as `"sans-serif"` (the machine has
//! no system fonts; the SVG names the same family).

use crate::compare::{Comparison, Estimate};
use anyhow::{anyhow, ensure, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The colours inputs get, in order: [`crate::plots::line_color`] (Okabe-Ito,
/// yellow last), one for each of the most inputs a comparison takes.
pub const COLOURS: usize = crate::compare::MAX_INPUTS;

fn colour(i: usize) -> RGBColor {
    crate::plots::line_color(i)
}

const FONT: &str = "sans-serif";
/// Figure size in pixels (PNG) and user units (SVG).
const SIZE: (u32, u32) = (900, 560);
const BAND_ALPHA: f64 = 0.2;

/// The profiles figure as (PNG bytes, SVG text).
pub fn profiles(c: &Comparison) -> Result<(Vec<u8>, String)> {
    ensure!(!c.profiles.is_empty(), "no profile to draw");
    ensure!(
        c.profiles.len() <= COLOURS,
        "{} profiles, more than the {} colours",
        c.profiles.len(),
        COLOURS
    );
    render(SIZE, |r| draw(r, c))
}

/// The probability-of-improvement figure as (PNG bytes, SVG text); `None` for
/// fewer than two folders. One row per pair (X given before Y), in X's colour.
pub fn poi(c: &Comparison) -> Result<Option<(Vec<u8>, String)>> {
    let rows = pairs(c).len() as u32;
    if rows == 0 {
        return Ok(None);
    }
    let size = (SIZE.0, 150 + 52 * rows);
    render(size, |r| draw_poi(r, c)).map(Some)
}

/// The rows of [`poi`]: (index of X, label of the row, P(X > Y)), X before Y.
fn pairs(c: &Comparison) -> Vec<(usize, String, Estimate)> {
    let mut v = Vec::new();
    for (a, x) in c.inputs.iter().enumerate() {
        for y in &c.inputs[a + 1..] {
            if let Some(p) = c.poi(&x.label, &y.label) {
                v.push((a, format!("P({} > {})", x.label, y.label), *p));
            }
        }
    }
    v
}

/// Draws a figure of `size` once as SVG; the PNG is rasterized from it
/// ([`crate::plots::render`]).
fn render(
    (w, h): (u32, u32),
    draw: impl FnOnce(&crate::plots::Area<'_>) -> Result<()>,
) -> Result<(Vec<u8>, String)> {
    let f = crate::plots::render(w, h, draw)?;
    Ok((f.png, f.svg))
}

/// One row per pair: its label above a horizontal bar over the interval and a
/// dot at the estimate; a dashed line at 0.5.
fn draw_poi<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Comparison) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let rows = pairs(c);
    let n = rows.len() as f64;
    let (top, rest) = root.split_vertically(62);
    top.draw(&Text::new(
        format!(
            "Probability of improvement over {} test set{}",
            c.sets.len(),
            if c.sets.len() == 1 { "" } else { "s" }
        ),
        (20, 10),
        (FONT, 21).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    top.draw(&Text::new(
        format!(
            "dot: P(X > Y), the mean over sets of Mann-Whitney U / (n m); bar: {:.0}% stratified bootstrap interval ({} resamples)",
            c.confidence * 100.0,
            c.reps
        ),
        (20, 38),
        (FONT, 14).into_font().color(&RGBColor(80, 80, 80)),
    ))
    .map_err(err)?;
    let mut chart = ChartBuilder::on(&rest)
        .margin(14)
        .margin_top(4)
        .x_label_area_size(48)
        .y_label_area_size(10)
        .build_cartesian_2d(0f64..1f64, 0f64..n)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .disable_y_axis()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .max_light_lines(1)
        .x_labels(11)
        .x_label_formatter(&|v| format!("{v:.1}"))
        .x_desc("P(X > Y): the chance that a seed of X scores above a seed of Y on a test set")
        .draw()
        .map_err(err)?;
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.5, 0.0), (0.5, n)],
            6,
            4,
            RGBColor(90, 90, 90).stroke_width(1),
        ))
        .map_err(err)?;
    for (k, (x, label, p)) in rows.iter().enumerate() {
        let colour = colour(*x);
        let y = n - k as f64 - 0.62;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(p.lo, y - 0.12), (p.hi, y + 0.12)],
                colour.mix(0.45).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (p.estimate, y),
                6,
                colour.filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{label} = {}", p.cell()),
                (0.01, n - k as f64 - 0.12),
                (FONT, 15).into_font().color(&BLACK),
            )))
            .map_err(err)?;
    }
    Ok(())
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
        let colour = colour(k);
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
        let colour = colour(k);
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
