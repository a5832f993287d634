//! The figures of `bench-suite compare`:
//!
//! * [`profiles`], the performance profiles (rliable's
//!   `plot_performance_profiles`): per run folder, the share of run x task
//!   scores above `tau` against `tau`, with its 95% stratified bootstrap band
//!   shaded;
//! * [`poi`], the probability of improvement (rliable's
//!   `plot_probability_of_improvement`): one row per pair of folders, P(X > Y)
//!   as a dot on its 95% interval, beside the line of no difference, 0.5;
//! * [`curves`], the learning curves on one test set: per run folder, the
//!   mean success over its seeds at each checkpoint against the environment
//!   steps trained (or the episodes, where a folder's seeds did not record
//!   the steps), with the 95% bootstrap interval of that mean shaded
//!   ([`curve_series`] gives the lines);
//! * [`steps`], success against steps on one test set: per run folder, a dot
//!   at its mean steps of successful episodes (as a multiple of the set's
//!   oracle steps where that is known) and its success IQM on the set, with
//!   both 95% intervals as bars ([`crate::compare_steps`]).
//!
//! Each is drawn once on an RGB bitmap (returned as PNG bytes) and once as SVG
//! text, from the same drawing code; nothing here touches the file system.
//! Colours are the Okabe-Ito palette (colour-blind safe) in input order. Text
//! uses the bundled DejaVu Sans, registered as `"sans-serif"` (the machine has
//! no system fonts; the SVG names the same family).

use crate::compare::{Comparison, Estimate, Input};
use crate::plots::{bootstrap_mean, Series};
use anyhow::{anyhow, ensure, Result};
use plotters::coord::types::RangedCoordf64;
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

/// The lines of [`curves`] on `set` (in every input's [`Input::curves`]):
/// one per input with a curve there, labelled `labels[k]` and coloured by its
/// position among all inputs, at the environment steps of its checkpoints
/// when every input's checkpoints have them, else at their episodes; the
/// x axis's name; `None` when no input has a checkpoint on `set`. The bands
/// are [`bootstrap_mean`]'s from `seed`.
pub fn curve_series(
    inputs: &[Input],
    labels: &[String],
    set: &str,
    seed: u64,
) -> Option<(&'static str, Vec<Series>)> {
    let curves: Vec<(usize, &Vec<crate::compare::CurveCheckpoint>)> = inputs
        .iter()
        .enumerate()
        .filter_map(|(k, i)| i.curves.get(set).filter(|c| !c.is_empty()).map(|c| (k, c)))
        .collect();
    if curves.is_empty() {
        return None;
    }
    let by_steps = curves
        .iter()
        .all(|(_, c)| c.iter().all(|p| p.env_steps.is_some()));
    let series = curves
        .iter()
        .map(|&(k, c)| {
            let per_x: Vec<(f64, Vec<f64>)> = c
                .iter()
                .map(|p| {
                    let x = match p.env_steps {
                        Some(s) if by_steps => s,
                        _ => f64::from(p.episode),
                    };
                    (x, p.success.clone())
                })
                .collect();
            let (points, band) = bootstrap_mean(&per_x, seed);
            Series {
                label: format!("{} ({} seeds)", labels[k], c[0].success.len()),
                points,
                band: Some(band),
                color: Some(k),
                ..Default::default()
            }
        })
        .collect();
    let x = if by_steps {
        "environment steps trained (mean over seeds)"
    } else {
        "episodes trained"
    };
    Some((x, series))
}

/// The learning-curve figure of `set` as (PNG bytes, SVG text), or `None`
/// when no input has a checkpoint on it ([`curve_series`]).
pub fn curves(
    inputs: &[Input],
    labels: &[String],
    set: &str,
    seed: u64,
) -> Result<Option<(Vec<u8>, String)>> {
    let Some((x_label, series)) = curve_series(inputs, labels, set, seed) else {
        return Ok(None);
    };
    let fig = crate::plots::multi_line(
        &format!("Learning curves on {set}: mean success over seeds, 95% bootstrap CI shaded"),
        x_label,
        "success",
        &series,
        false,
        // a little above 1, so lines at 1 do not hide in the frame
        Some((0.0, 1.04)),
    )?;
    Ok(Some((fig.png, fig.svg)))
}

/// The success-against-steps figure of `set` (one of `c.sets`) as (PNG bytes,
/// SVG text), or `None` when no folder has a successful episode there.
pub fn steps(c: &Comparison, set: &str) -> Result<Option<(Vec<u8>, String)>> {
    let Some(st) = c.steps.iter().find(|s| s.set == set) else {
        return Ok(None);
    };
    let points: Vec<StepsPoint<'_>> = st
        .inputs
        .iter()
        .enumerate()
        .filter_map(|(k, i)| {
            let x = if st.oracle.is_some() {
                i.per_oracle
            } else {
                i.steps
            };
            x.map(|x| (k, i.label.as_str(), x, i.success_iqm))
        })
        .collect();
    if points.is_empty() {
        return Ok(None);
    }
    ensure!(
        st.inputs.len() <= COLOURS,
        "{} folders, more than the {} colours",
        st.inputs.len(),
        COLOURS
    );
    let x_desc = match st.oracle {
        Some(o) => format!(
            "steps of successful episodes / the oracle's ({o:.1}), mean over the seeds with a success"
        ),
        None => "steps of successful episodes, mean over the seeds with a success".to_string(),
    };
    let extent = |f: fn(&StepsPoint<'_>) -> (f64, f64)| {
        let (a, b) = points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (lo, hi)| {
                (a.min(lo), b.max(hi))
            });
        let w = (b - a).max(1e-3 * b.abs().max(1.0));
        (a - 0.08 * w, b + 0.08 * w)
    };
    // the goal's lines inside the axes: its steps only where they are a ratio
    let goal = c
        .goal
        .map(|g| (st.oracle.map(|_| g.steps_per_oracle), g.success));
    // a range widened to hold `v` with a margin of 2% of the range
    let around = |(a, b): (f64, f64), v: Option<f64>| {
        let m = 0.02 * (b - a);
        v.map_or((a, b), |v| (a.min(v - m), b.max(v + m)))
    };
    let xs = around(extent(|p| (p.2.lo, p.2.hi)), goal.and_then(|g| g.0));
    let ys = around(extent(|p| (p.3.lo, p.3.hi)), goal.map(|g| g.1));
    let ys = (ys.0.max(0.0), ys.1.min(1.02));
    let title = format!("Success against steps on {set}: one dot per run folder");
    // the legend goes under the chart, a row per folder and one for the goal
    let rows = points.len() + usize::from(goal.is_some());
    let size = (SIZE.0, SIZE.1 + LEGEND_ROW * rows as u32 + 12);
    let chart = StepsChart {
        title: &title,
        x_desc: &x_desc,
        points: &points,
        goal,
        xs,
        ys,
    };
    render(size, |r| draw_steps(r, c, &chart)).map(Some)
}

/// One dot of [`steps`]: the folder's position, label, steps (or their ratio
/// to the oracle's) and success IQM.
type StepsPoint<'a> = (usize, &'a str, Estimate, Estimate);

/// What [`draw_steps`] draws besides the comparison's numbers.
#[derive(Clone, Copy)]
struct StepsChart<'a> {
    /// The figure's title.
    title: &'a str,
    /// The x axis's name.
    x_desc: &'a str,
    /// One dot per folder with steps.
    points: &'a [StepsPoint<'a>],
    /// The goal's steps (as a ratio, where the oracle is known) and success.
    goal: Option<(Option<f64>, f64)>,
    /// The x axis's range.
    xs: (f64, f64),
    /// The y axis's range.
    ys: (f64, f64),
}

/// Height of one row of [`steps`]' legend.
const LEGEND_ROW: u32 = 26;

/// Decimals that tell apart the ticks of an axis over `lo..hi` (about 6
/// ticks): at least 2.
fn decimals(lo: f64, hi: f64) -> usize {
    let step = (hi - lo) / 6.0;
    if step.is_finite() && step > 0.0 {
        (-step.log10()).ceil().max(2.0) as usize
    } else {
        2
    }
}

/// One dot per folder at (steps, success IQM) with both intervals as bars,
/// and under the chart a legend row per folder with its numbers.
fn draw_steps<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Comparison,
    chart: &StepsChart<'_>,
) -> Result<()> {
    let StepsChart {
        title,
        x_desc,
        points,
        goal,
        xs: (x0, x1),
        ys: (y0, y1),
    } = *chart;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let (top, rest) = root.split_vertically(62);
    let (rest, legend) = rest.split_vertically(SIZE.1 - 62);
    let caption = format!(
        "bars: {:.0}% bootstrap intervals over seeds ({} resamples, seed {})",
        c.confidence * 100.0,
        c.reps,
        c.seed
    );
    heading(&top, title, &caption, 14)?;
    let mut chart = chart_on(
        &rest,
        Axis {
            range: (x0, x1),
            ticks: 8,
            decimals: decimals(x0, x1),
            desc: x_desc,
        },
        Axis {
            range: (y0, y1),
            ticks: 6,
            decimals: decimals(y0, y1),
            desc: "success IQM (final, over seeds)",
        },
    )?;
    if let Some((steps, success)) = goal {
        let grey = RGBColor(90, 90, 90).stroke_width(2);
        let mut lines = vec![vec![(x0, success), (x1, success)]];
        lines.extend(steps.map(|r| vec![(r, y0), (r, y1)]));
        for l in lines {
            chart
                .draw_series(DashedLineSeries::new(l, 8, 5, grey))
                .map_err(err)?;
        }
    }
    for &(k, _, x, y) in points {
        let colour = colour(k);
        let bars = [
            vec![(x.lo, y.estimate), (x.hi, y.estimate)],
            vec![(x.estimate, y.lo), (x.estimate, y.hi)],
        ];
        chart
            .draw_series(
                bars.into_iter()
                    .map(|b| PathElement::new(b, colour.stroke_width(2))),
            )
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (x.estimate, y.estimate),
                6,
                colour.filled(),
            )))
            .map_err(err)?;
    }
    if let (Some(g), Some((steps, _))) = (c.goal, goal) {
        let top = 10 + LEGEND_ROW as i32 * points.len() as i32;
        // a dashed swatch: three dashes
        for x in [78, 88, 98] {
            legend
                .draw(&PathElement::new(
                    vec![(x, top + 8), (x + 6, top + 8)],
                    RGBColor(90, 90, 90).stroke_width(2),
                ))
                .map_err(err)?;
        }
        let text = match steps {
            Some(r) => format!(
                "dashed: the goal, success IQM at least {} with steps at most {r}x the oracle's",
                g.success
            ),
            None => format!(
                "dashed: the goal's success IQM, {} (its steps need the oracle's, unknown for this set)",
                g.success
            ),
        };
        legend
            .draw(&Text::new(
                text,
                (108, top),
                (FONT, 15).into_font().color(&BLACK),
            ))
            .map_err(err)?;
    }
    for (row, &(k, label, x, y)) in points.iter().enumerate() {
        let top = 10 + LEGEND_ROW as i32 * row as i32;
        legend
            .draw(&Circle::new((92, top + 8), 6, colour(k).filled()))
            .map_err(err)?;
        legend
            .draw(&Text::new(
                format!(
                    "{label}: steps {:.2} [{:.2}, {:.2}], success {}",
                    x.estimate,
                    x.lo,
                    x.hi,
                    y.cell()
                ),
                (108, top),
                (FONT, 15).into_font().color(&BLACK),
            ))
            .map_err(err)?;
    }
    Ok(())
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

/// Draws a figure's title and, under it in grey, its caption of `size`
/// points on `top`.
fn heading<DB: DrawingBackend>(
    top: &DrawingArea<DB, Shift>,
    title: &str,
    caption: &str,
    size: u32,
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the figure: {e}");
    top.draw(&Text::new(
        title.to_string(),
        (20, 10),
        (FONT, 21).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    top.draw(&Text::new(
        caption.to_string(),
        (20, 38),
        (FONT, size).into_font().color(&RGBColor(80, 80, 80)),
    ))
    .map_err(err)?;
    Ok(())
}

/// One axis of [`chart_on`].
struct Axis<'a> {
    /// From and to, in data units.
    range: (f64, f64),
    /// About how many tick labels.
    ticks: usize,
    /// Decimals of a tick label.
    decimals: usize,
    /// The axis's name.
    desc: &'a str,
}

/// A chart over `x` by `y` on `area` with its mesh drawn in the style of
/// these figures (light grid, DejaVu Sans labels).
fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: Axis<'_>,
    y: Axis<'_>,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the figure: {e}");
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .margin_top(4)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x.range.0..x.range.1, y.range.0..y.range.1)
        .map_err(err)?;
    let (dx, dy) = (x.decimals, y.decimals);
    chart
        .configure_mesh()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .max_light_lines(1)
        .x_labels(x.ticks)
        .y_labels(y.ticks)
        .x_label_formatter(&|v| format!("{v:.dx$}"))
        .y_label_formatter(&|v| format!("{v:.dy$}"))
        .x_desc(x.desc)
        .y_desc(y.desc)
        .draw()
        .map_err(err)?;
    Ok(chart)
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
    let title = format!(
        "Probability of improvement over {} test set{}",
        c.sets.len(),
        if c.sets.len() == 1 { "" } else { "s" }
    );
    let caption = format!(
        "dot: P(X > Y), the mean over sets of Mann-Whitney U / (n m); bar: {:.0}% stratified bootstrap interval ({} resamples)",
        c.confidence * 100.0,
        c.reps
    );
    heading(&top, &title, &caption, 14)?;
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
    heading(&top, &title, &caption, 15)?;
    let mut chart = chart_on(
        &rest,
        Axis {
            range: (0.0, 1.0),
            ticks: 11,
            decimals: 1,
            desc: "success rate τ (final, per seed and test set)",
        },
        Axis {
            range: (0.0, 1.02),
            ticks: 6,
            decimals: 1,
            desc: "fraction of runs with score > τ",
        },
    )?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::CurveCheckpoint;
    use std::collections::BTreeMap;

    fn input(agent: &str, curve: Vec<CurveCheckpoint>) -> Input {
        Input {
            dir: agent.into(),
            agent: agent.into(),
            config_sha256: String::new(),
            episodes: 100,
            sets: vec![("standard".into(), String::new())],
            seeds: vec![0, 1],
            scores: BTreeMap::new(),
            steps: BTreeMap::new(),
            missing: BTreeMap::new(),
            curves: BTreeMap::from([("standard".to_string(), curve)]),
        }
    }

    fn point(episode: u32, env_steps: Option<f64>, success: &[f64]) -> CurveCheckpoint {
        CurveCheckpoint::at(episode, env_steps, success)
    }

    #[test]
    fn curve_lines_are_the_seed_means_at_the_mean_steps_or_else_at_the_episodes() {
        let labels = vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let a = input(
            "a",
            vec![
                point(50, Some(400.0), &[0.2, 0.4]),
                point(100, Some(900.0), &[0.5, 0.9]),
            ],
        );
        let b = input("b", vec![point(100, Some(1000.0), &[1.0, 1.0])]);
        let none = input("c", Vec::new());
        let (x, lines) =
            curve_series(&[a.clone(), none.clone(), b], &labels, "standard", 0).unwrap();
        assert_eq!(x, "environment steps trained (mean over seeds)");
        assert_eq!(lines.len(), 2, "a folder without checkpoints has no line");
        assert_eq!(lines[0].label, "a (2 seeds)");
        assert_eq!(
            lines[0].points,
            [(400.0, 0.30000000000000004), (900.0, 0.7)]
        );
        // the colour is the folder's position among all of them
        assert_eq!((lines[0].color, lines[1].color), (Some(0), Some(2)));
        let band = lines[0].band.as_ref().unwrap();
        assert!(band
            .iter()
            .zip(&lines[0].points)
            .all(|(b, p)| b.0 == p.0 && b.1 <= p.1 && p.1 <= b.2));
        // one folder without steps puts every line at episodes
        let old = input("b", vec![point(100, None, &[1.0])]);
        let (x, lines) = curve_series(&[a, old], &labels, "standard", 0).unwrap();
        assert_eq!(x, "episodes trained");
        assert_eq!(lines[0].points[0].0, 50.0);
        assert_eq!(lines[1].points, [(100.0, 1.0)]);
        assert!(curve_series(&[none], &labels, "standard", 0).is_none());
        assert!(curves(&[input("a", Vec::new())], &labels, "standard", 0)
            .unwrap()
            .is_none());
    }
}
