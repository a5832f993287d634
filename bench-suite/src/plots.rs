//! Figures for the benchmark report, rendered in memory as PNG bytes.
//!
//! * [`learning_curve`]: Fig. 4, success (left axis) and optionally steps
//!   (right axis) against the training episode, each a line with an optional
//!   shaded band.
//! * [`multi_line`]: several [`Series`] on one chart, optionally with a
//!   logarithmic x axis (configuration comparisons, generalization curves).
//! * [`path_figure`]: Fig. 5a, a world with the agent's path over it, a green
//!   start dot, a red end dot and dotted view windows.
//! * [`start_map_figure`]: the world with every start coloured by its success
//!   rate (red 0, yellow 0.5, green 1): where on the map an agent fails.
//! * [`qvalue_figure`]: Fig. 5b, the four Q-values at each step (top) and the
//!   same values sorted descending (bottom).
//! * [`bar_chart`]: one horizontal [`Bar`] per configuration with an error bar
//!   and an optional marker for the report's value.
//!
//! Every function returns the bytes of an RGB PNG and never touches the file
//! system; the caller decides where the bytes go. Text uses the bundled DejaVu
//! Sans, registered once as `"sans-serif"` (the machine has no system fonts).
//! Values that are not finite are skipped (a line breaks there); inputs with
//! nothing drawable give an `Err`. Each function's doc says which is which.
//! Lines and bands are clipped to the plotting area by this module, because
//! plotters itself draws out-of-range values over the axes and margins.

use std::sync::OnceLock;

use anyhow::{bail, ensure, Context, Result};
use glam::IVec2;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

/// One line of a chart, with an optional shaded band around it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points; drawn in x order, breaking the line at non-finite y.
    pub points: Vec<(f64, f64)>,
    /// Optional band as `(x, lo, hi)`, e.g. mean ± standard deviation; drawn
    /// in x order, breaking at non-finite bounds (`lo > hi` is swapped).
    pub band: Option<Vec<(f64, f64, f64)>>,
}

/// One bar of [`bar_chart`]: a measured value, its interval and, optionally,
/// the value the report gives for the same configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Bar {
    /// Configuration name, written beside the bar.
    pub label: String,
    /// Bar length (measured value).
    pub value: f64,
    /// Lower end of the error bar.
    pub lo: f64,
    /// Upper end of the error bar.
    pub hi: f64,
    /// The report's value, drawn as a diamond with legend entry "report".
    pub reference: Option<f64>,
}

const FONT: &str = "sans-serif";
const TITLE_FONT: u32 = 22;
const LABEL_FONT: u32 = 15;
const DESC_FONT: u32 = 18;
const LEGEND_FONT: u32 = 15;
const LEGEND_ROW: u32 = 24;
const LEGEND_GAP: i32 = 26;
const SWATCH_W: i32 = 28;
const TITLE_H: u32 = 36;
const LINE_WIDTH: u32 = 2;
const BAND_ALPHA: f64 = 0.2;
const CHART_SIZE: (u32, u32) = (900, 500);
const QVALUE_SIZE: (u32, u32) = (900, 760);
const MAX_PIXELS: u64 = 64 * 1024 * 1024;
const MAX_BARS: usize = 100;

const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
const GRID_LIGHT: RGBColor = RGBColor(240, 240, 240);
/// Line colours, in the order series are given (the "tab10" palette).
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
/// Sorted Q-values: best (darkest) to worst (lightest).
const RANK_COLORS: [RGBColor; 4] = [
    RGBColor(8, 48, 107),
    RGBColor(33, 113, 181),
    RGBColor(107, 174, 214),
    RGBColor(166, 206, 227),
];
const PATH_COLOR: RGBColor = RGBColor(30, 144, 255);
const VIEW_COLOR: RGBColor = RGBColor(255, 215, 0);
const START_COLOR: RGBColor = RGBColor(0, 200, 0);
const END_COLOR: RGBColor = RGBColor(230, 0, 0);
const REFERENCE_COLOR: RGBColor = RGBColor(20, 20, 20);
const ACTION_NAMES: [&str; 4] = ["up", "down", "left", "right"];

/// Starts a mesh with the module's fonts and grid colours.
macro_rules! styled_mesh {
    ($chart:expr) => {{
        let mut mesh = $chart.configure_mesh();
        mesh.label_style((FONT, LABEL_FONT))
            .axis_desc_style((FONT, DESC_FONT))
            .bold_line_style(GRID_BOLD)
            .light_line_style(GRID_LIGHT)
            .max_light_lines(4)
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label);
        mesh
    }};
}

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Pt = (f64, f64);

/// Fig. 4: success against training episode on the left axis (fixed range
/// 0..1) and, when `right` is given, steps on a secondary right axis whose
/// range starts at 0 (or below, for negative values) and fits the data.
///
/// Each series is a line with its band shaded; the legend sits above the
/// chart and marks the right series "(right axis)". The figure is 900 x 500.
///
/// Degenerate input: a series with no finite point (empty, or all NaN) is an
/// `Err`; a single point is drawn as a dot; a single x value gets an x range
/// of ± 0.5 (or ± 10 %) around it; success values or bands outside 0..1 are
/// clipped at the axis.
pub fn learning_curve(title: &str, left: &Series, right: Option<&Series>) -> Result<Vec<u8>> {
    let l = Prepared::new(left, &|_| true);
    ensure!(
        !l.is_empty(),
        "learning_curve: series {:?} has no finite point",
        left.label
    );
    let r = match right {
        Some(s) => {
            let p = Prepared::new(s, &|_| true);
            ensure!(
                !p.is_empty(),
                "learning_curve: right series {:?} has no finite point",
                s.label
            );
            Some(p)
        }
        None => None,
    };
    let (x0, x1) = union(l.x_extent(), r.as_ref().and_then(Prepared::x_extent))
        .context("learning_curve: no finite x")?;
    let (x0, x1) = linear_axis(x0, x1, 0.0)?;
    let steps = match &r {
        Some(p) => {
            let (lo, hi) = p.y_extent().context("learning_curve: no finite steps")?;
            zero_based_axis(lo, hi)?
        }
        None => (0.0, 1.0),
    };
    let l = l.limited((0.0, 1.0));
    let r = r.map(|p| p.limited(steps));
    let (c_left, c_right) = (PALETTE[0], PALETTE[1]);
    let mut items = vec![LegendItem::line(&left.label, c_left, l.has_band())];
    if let (Some(s), Some(p)) = (right, &r) {
        let label = format!("{} (right axis)", s.label);
        items.push(LegendItem::line(&label, c_right, p.has_band()));
    }
    let (w, h) = CHART_SIZE;
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .right_y_label_area_size(if r.is_some() { 78 } else { 0 })
            .build_cartesian_2d(x0..x1, 0.0..1.0)?
            .set_secondary_coord(x0..x1, steps.0..steps.1);
        styled_mesh!(chart)
            .x_desc("episode")
            .y_desc("success")
            .draw()?;
        if r.is_some() {
            chart
                .configure_secondary_axes()
                .label_style((FONT, LABEL_FONT))
                .axis_desc_style((FONT, DESC_FONT))
                .y_label_formatter(&tick_label)
                .y_desc("steps")
                .draw()?;
        }
        draw_bands(root, chart.plotting_area(), &l, c_left)?;
        if let Some(p) = &r {
            draw_bands(root, chart.secondary_plotting_area(), p, c_right)?;
        }
        draw_lines(root, chart.plotting_area(), &l, c_left)?;
        if let Some(p) = &r {
            draw_lines(root, chart.secondary_plotting_area(), p, c_right)?;
        }
        Ok(())
    })
}

/// Several lines with their bands and a legend above the chart, 900 x 500.
/// With `log_x` the x axis is logarithmic (e.g. number of training worlds);
/// `y_range` fixes the y axis (lines and bands are clipped to it), otherwise
/// it fits the data with 5 % padding.
///
/// Degenerate input: no series, no finite point in any series, a `y_range`
/// that is not finite and increasing, or (with `log_x`) no point with x > 0
/// is an `Err`. With `log_x`, points with x <= 0 are skipped. A series with
/// no finite point still gets its legend entry; single points are drawn as
/// dots; all-equal x or y values get a range of ± 0.5 (or ± 10 %) around them
/// (x a factor 2 either side on a log axis).
pub fn multi_line(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    y_range: Option<(f64, f64)>,
) -> Result<Vec<u8>> {
    ensure!(!series.is_empty(), "multi_line: no series to draw");
    if let Some((lo, hi)) = y_range {
        ensure!(
            lo.is_finite() && hi.is_finite() && lo < hi,
            "multi_line: y range {lo}..{hi} is not a finite increasing range"
        );
    }
    let keep: &dyn Fn(f64) -> bool = if log_x { &|x| x > 0.0 } else { &|_| true };
    let prepared: Vec<Prepared> = series.iter().map(|s| Prepared::new(s, keep)).collect();
    let xs = prepared.iter().filter_map(Prepared::x_extent).reduce(merge);
    let ys = prepared.iter().filter_map(Prepared::y_extent).reduce(merge);
    let (Some((x0, x1)), Some((lo, hi))) = (xs, ys) else {
        if log_x {
            bail!("multi_line: no series has a finite point with x > 0 (log x axis)");
        }
        bail!("multi_line: no series has a finite point");
    };
    let y = match y_range {
        Some(r) => r,
        None => linear_axis(lo, hi, 0.05)?,
    };
    let colored: Vec<(&Prepared, RGBColor)> = prepared
        .iter()
        .enumerate()
        .map(|(i, p)| (p, PALETTE[i % PALETTE.len()]))
        .collect();
    let items: Vec<LegendItem> = series
        .iter()
        .zip(&colored)
        .map(|(s, &(p, c))| LegendItem::line(&s.label, c, p.has_band()))
        .collect();
    let spec = LineChart {
        x_label,
        y_label,
        y,
        series: colored,
        marks: Vec::new(),
        x_fmt: None,
    };
    let (w, h) = CHART_SIZE;
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        if log_x {
            let (a, b) = log_axis(x0, x1)?;
            draw_line_chart(root, &area, (a..b).log_scale(), &spec)
        } else {
            let (a, b) = linear_axis(x0, x1, 0.0)?;
            draw_line_chart(root, &area, a..b, &spec)
        }
    })
}

/// Fig. 5a: `world` drawn as an image, each pixel a `scale` x `scale` block
/// in its gray level, with the agent's `path` as a blue line through the
/// block centres, a green dot at `path[0]`, a red dot at its last position,
/// and a dotted yellow outline of the `view` x `view` window centred on each
/// position in `views_at` (for an even `view`, the window starts `view / 2`
/// before the position). The image is `width * scale` x `height * scale`,
/// with no axes or margins.
///
/// Degenerate input: `scale == 0` or an image over 64 Mi pixels is an `Err`.
/// An empty path draws no line and no dots; a one-position path draws only
/// the start dot (it covers the end dot). Positions off the map (one step
/// off, after the agent left it, or further) are clipped, so a path ending
/// one step off the map shows half its red dot at the map's edge.
/// `view == 0` draws no windows.
pub fn path_figure(
    world: &worldgen::World,
    path: &[IVec2],
    views_at: &[IVec2],
    view: u32,
    scale: u32,
) -> Result<Vec<u8>> {
    ensure!(scale >= 1, "path_figure: scale must be at least 1");
    let (ww, wh) = (world.width(), world.height());
    let w = ww
        .checked_mul(scale)
        .with_context(|| format!("path_figure: {ww} x scale {scale} overflows"))?;
    let h = wh
        .checked_mul(scale)
        .with_context(|| format!("path_figure: {wh} x scale {scale} overflows"))?;
    let mut buf = vec![0u8; pixel_bytes(w, h)?];
    let (s, row_bytes) = (scale as usize, w as usize * 3);
    if ww > 0 {
        for (y, cells) in world.cells().chunks(ww as usize).enumerate() {
            let first = y * s * row_bytes;
            let (row, rest) = buf[first..first + s * row_bytes].split_at_mut(row_bytes);
            for (x, cell) in cells.iter().enumerate() {
                row[x * s * 3..(x + 1) * s * 3].fill(world.level_of(*cell));
            }
            for copy in rest.chunks_mut(row_bytes) {
                copy.copy_from_slice(row);
            }
        }
    }
    render_on(buf, w, h, |root| {
        for &p in views_at {
            dotted_square(root, p, view, scale, (w, h))?;
        }
        let sf = f64::from(scale);
        let centre = |p: IVec2| {
            (
                f64::from(p.x) * sf + (sf - 1.0) / 2.0,
                f64::from(p.y) * sf + (sf - 1.0) / 2.0,
            )
        };
        let bounds = Rect {
            x0: -sf,
            y0: -sf,
            x1: f64::from(w) + sf,
            y1: f64::from(h) + sf,
        };
        let pts: Vec<Pt> = path.iter().map(|&p| centre(p)).collect();
        let style = PATH_COLOR.stroke_width((scale / 3).max(1));
        for part in clip_polyline(&pts, bounds) {
            draw_polyline(root, &part, style)?;
        }
        let radius = f64::from(scale.clamp(3, 40));
        let dot_area = bounds.grow(radius);
        for (p, color) in [(path.last(), END_COLOR), (path.first(), START_COLOR)] {
            if let Some(&p) = p {
                let c = centre(p);
                if dot_area.contains(c) {
                    let c = px(c);
                    root.draw(&Circle::new(c, radius as i32, color.filled()))?;
                    root.draw(&Circle::new(c, radius as i32, BLACK.stroke_width(1)))?;
                }
            }
        }
        Ok(())
    })
}

/// Success from every start, over the world: each start cell filled with
/// [`success_color`] of its rate (0 red, 0.5 yellow, 1 green), other
/// background cells black, path cells gray (a gray centre also marks a path
/// cell that is a start), target cells white. Cells are `scale` pixels wide;
/// a title and a colour bar take a strip across the top.
///
/// Degenerate input: `scale == 0`, `starts` and `rates` of different lengths,
/// no starts, a start off the map, or an image over 64 Mi pixels is an `Err`;
/// a rate that is not finite leaves its cell unfilled.
pub fn start_map_figure(
    world: &worldgen::World,
    starts: &[IVec2],
    rates: &[f64],
    title: &str,
    scale: u32,
) -> Result<Vec<u8>> {
    ensure!(scale >= 1, "start_map_figure: scale must be at least 1");
    ensure!(
        starts.len() == rates.len(),
        "start_map_figure: {} starts but {} rates",
        starts.len(),
        rates.len()
    );
    ensure!(!starts.is_empty(), "start_map_figure: no starts");
    if let Some(p) = starts.iter().find(|&&p| !world.contains(p)) {
        bail!("start_map_figure: start ({}, {}) is off the map", p.x, p.y);
    }
    const HEAD: u32 = 96;
    let (ww, wh) = (world.width(), world.height());
    let map_w = ww
        .checked_mul(scale)
        .context("start_map_figure: the map is too large")?;
    let w = map_w.max(420);
    let map_h = wh
        .checked_mul(scale)
        .context("start_map_figure: the map is too large")?;
    let h = map_h
        .checked_add(HEAD)
        .context("start_map_figure: the map is too large")?;
    pixel_bytes(w, h)?;
    let s = scale as i32;
    let x0 = (w - map_w) as i32 / 2;
    let y0 = HEAD as i32;
    let cell = |p: IVec2, inset: i32| {
        [
            (x0 + p.x * s + inset, y0 + p.y * s + inset),
            (x0 + (p.x + 1) * s - inset, y0 + (p.y + 1) * s - inset),
        ]
    };
    render(w, h, |root| {
        let style = (FONT, LEGEND_FONT + 2)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        root.draw(&Text::new(title.to_string(), (w as i32 / 2, 8), style))?;
        // colour bar 0 .. 1
        let (bx, bw, by) = (w as i32 / 2 - 150, 300, 40);
        for i in 0..bw {
            let c = success_color(f64::from(i) / f64::from(bw - 1));
            root.draw(&Rectangle::new(
                [(bx + i, by), (bx + i + 1, by + 16)],
                c.filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx, by), (bx + bw, by + 16)],
            BLACK.stroke_width(1),
        ))?;
        let label = (FONT, LABEL_FONT)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (v, t) in [(0.0, "0"), (0.5, "0.5"), (1.0, "1")] {
            let x = bx + (v * f64::from(bw)) as i32;
            root.draw(&Text::new(t.to_string(), (x, by + 20), label.clone()))?;
        }
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + map_w as i32, y0 + map_h as i32)],
            RGBColor(0, 0, 0).filled(),
        ))?;
        for p in world.points() {
            let c = world.get(p);
            if c != worldgen::Cell::Background {
                let l = world.level_of(c);
                root.draw(&Rectangle::new(cell(p, 0), RGBColor(l, l, l).filled()))?;
            }
        }
        for (&p, &r) in starts.iter().zip(rates) {
            if !r.is_finite() {
                continue;
            }
            root.draw(&Rectangle::new(cell(p, 0), success_color(r).filled()))?;
            if world.get(p) == worldgen::Cell::Path && s >= 3 {
                root.draw(&Rectangle::new(
                    cell(p, s / 3),
                    RGBColor(128, 128, 128).filled(),
                ))?;
            }
        }
        Ok(())
    })
}

/// The colour of a success rate: red (0) through yellow (0.5) to green (1),
/// clamped to [0, 1].
pub fn success_color(rate: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [215.0, 48.0, 39.0]),
        (0.5, [254.0, 224.0, 139.0]),
        (1.0, [26.0, 152.0, 80.0]),
    ];
    let r = if rate.is_finite() {
        rate.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = if r <= 0.5 {
        (STOPS[0], STOPS[1])
    } else {
        (STOPS[1], STOPS[2])
    };
    let t = (r - a.0) / (b.0 - a.0);
    let mix = |i: usize| (a.1[i] + (b.1[i] - a.1[i]) * t).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// Fig. 5b, 900 x 760, two panels from `split_evenly((2, 1))`. Top: the four
/// Q-values of `q` (up, down, left, right, by index as in `worldgen`'s
/// actions) against the step index (0-based), with a black ring on the value
/// of the chosen action `actions[t]`. Bottom: at each step the four values
/// sorted descending (best to 4th), with the same rings, so a step where the
/// chosen action is not the best (a random action) stands out.
///
/// Degenerate input: no steps, no finite Q-value, more actions than steps, or
/// an action index above 3 is an `Err`. Fewer actions than steps is allowed
/// (e.g. no action at the final state): only the given steps are ringed.
/// Non-finite Q-values are skipped (lines break; sorting ranks only the
/// finite ones). A single step is drawn as dots; all-equal values get a y
/// range of ± 0.5 (or ± 10 %).
pub fn qvalue_figure(q: &[[f32; 4]], actions: &[usize]) -> Result<Vec<u8>> {
    ensure!(!q.is_empty(), "qvalue_figure: no steps");
    ensure!(
        actions.len() <= q.len(),
        "qvalue_figure: {} actions for {} steps",
        actions.len(),
        q.len()
    );
    if let Some((t, a)) = actions.iter().enumerate().find(|&(_, &a)| a >= 4) {
        bail!("qvalue_figure: action {a} at step {t} is not one of 0..4");
    }
    let (lo, hi) = extent(q.iter().flatten().map(|&v| f64::from(v)))
        .context("qvalue_figure: no finite Q-value")?;
    let y = linear_axis(lo, hi, 0.05)?;
    let (x0, x1) = linear_axis(0.0, (q.len() - 1) as f64, 0.0)?;
    let column = |label: &str, f: &dyn Fn(&[f32; 4]) -> f64| {
        let points = q.iter().enumerate().map(|(t, v)| (t as f64, f(v)));
        let s = Series {
            label: label.to_string(),
            points: points.collect(),
            band: None,
        };
        Prepared::new(&s, &|_| true)
    };
    let by_action: Vec<Prepared> = (0..4)
        .map(|a| column(ACTION_NAMES[a], &|v| f64::from(v[a])))
        .collect();
    let rank_names = ["best", "2nd", "3rd", "4th"];
    let by_rank: Vec<Prepared> = (0..4)
        .map(|k| {
            column(rank_names[k], &|v| {
                let mut s: Vec<f64> = v
                    .iter()
                    .map(|&x| f64::from(x))
                    .filter(|x| x.is_finite())
                    .collect();
                s.sort_by(|a, b| b.total_cmp(a));
                s.get(k).copied().unwrap_or(f64::NAN)
            })
        })
        .collect();
    let marks: Vec<Pt> = actions
        .iter()
        .enumerate()
        .map(|(t, &a)| (t as f64, f64::from(q[t][a])))
        .filter(|p| p.1.is_finite())
        .collect();
    let legend = |names: &[&str], colors: &[RGBColor]| {
        let mut items: Vec<LegendItem> = names
            .iter()
            .zip(colors)
            .map(|(n, &c)| LegendItem::line(n, c, false))
            .collect();
        items.push(LegendItem {
            label: "chosen action".to_string(),
            color: BLACK,
            swatch: Swatch::Ring,
        });
        items
    };
    let top_items = legend(&ACTION_NAMES, &PALETTE[..4]);
    let bottom_items = legend(&rank_names, &RANK_COLORS);
    let step_fmt = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 {
            format!("{}", v.round())
        } else {
            String::new()
        }
    };
    let top = LineChart {
        x_label: "step",
        y_label: "Q-value",
        y,
        series: by_action.iter().zip(PALETTE).collect(),
        marks: marks.clone(),
        x_fmt: Some(&step_fmt),
    };
    let bottom = LineChart {
        y_label: "sorted Q-value",
        series: by_rank.iter().zip(RANK_COLORS).collect(),
        marks,
        ..top.clone()
    };
    let (w, h) = QVALUE_SIZE;
    render(w, h, |root| {
        let panels = root.split_evenly((2, 1));
        let area = header(&panels[0], "Q-values at each step", &top_items)?;
        draw_line_chart(root, &area, x0..x1, &top)?;
        let area = header(
            &panels[1],
            "Q-values sorted descending at each step",
            &bottom_items,
        )?;
        draw_line_chart(root, &area, x0..x1, &bottom)
    })
}

/// One horizontal bar per configuration (first bar at the top), 900 pixels
/// wide and 40 pixels per bar tall (at least 300), with a black error bar
/// from `lo` to `hi` and, where `reference` is `Some`, a dark diamond at the
/// report's value (legend entry "report"). The value axis, labelled
/// `y_label`, always includes 0; labels are written left of the bars, in a
/// smaller font if long and cut with "…" if still longer than 40 % of the
/// width.
///
/// Degenerate input: no bars or more than 100 is an `Err`. A non-finite
/// `value` draws no bar and "n/a" instead; non-finite `lo` or `hi` draws no
/// error bar (`lo > hi` is swapped); a non-finite reference draws no diamond.
/// All-zero or all-NaN values give a 0..0.5 axis.
pub fn bar_chart(title: &str, y_label: &str, bars: &[Bar]) -> Result<Vec<u8>> {
    ensure!(!bars.is_empty(), "bar_chart: no bars to draw");
    ensure!(
        bars.len() <= MAX_BARS,
        "bar_chart: {} bars, at most {MAX_BARS} fit one figure",
        bars.len()
    );
    ensure_font()?;
    let n = bars.len();
    let values = bars
        .iter()
        .flat_map(|b| [b.value, b.lo, b.hi, b.reference.unwrap_or(f64::NAN)]);
    let (lo, hi) = extent(values.chain([0.0])).context("bar_chart: no finite value")?;
    let (x0, x1) = zero_based_axis(lo, hi)?;
    let (w, h) = (CHART_SIZE.0, (130 + 40 * n as u32).max(300));
    let max_label = (w as f64 * 0.4) as u32;
    let (label_size, labels) = fit_labels(bars.iter().map(|b| b.label.as_str()), max_label)?;
    let label_font = (FONT, label_size).into_font();
    let mut label_w = 0;
    for l in &labels {
        label_w = label_w.max(label_font.box_size(l)?.0);
    }
    let bar_color = PALETTE[0];
    let mut items = vec![
        LegendItem {
            label: "measured".to_string(),
            color: bar_color,
            swatch: Swatch::Bar,
        },
        LegendItem {
            label: "interval".to_string(),
            color: BLACK,
            swatch: Swatch::ErrorBar,
        },
    ];
    if bars.iter().any(|b| b.reference.is_some_and(f64::is_finite)) {
        items.push(LegendItem {
            label: "report".to_string(),
            color: REFERENCE_COLOR,
            swatch: Swatch::Diamond,
        });
    }
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .margin_right(28)
            .x_label_area_size(48)
            .y_label_area_size(label_w + 16)
            .build_cartesian_2d(x0..x1, -0.5..(n as f64 - 0.5))?;
        styled_mesh!(chart)
            .disable_y_mesh()
            .y_labels(0)
            .x_desc(y_label)
            .draw()?;
        let plot = chart.plotting_area();
        if x0 < 0.0 {
            let zero = [(0.0, -0.5), (0.0, n as f64 - 0.5)];
            plot.draw(&PathElement::new(zero, BLACK.stroke_width(1)))?;
        }
        let error_style = BLACK.stroke_width(2);
        for (i, (b, label)) in bars.iter().zip(&labels).enumerate() {
            let yc = (n - 1 - i) as f64;
            let (lx, ly) = plot.map_coordinate(&(x0, yc));
            let style = label_font
                .color(&BLACK)
                .pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(label.clone(), (lx - 8, ly), style))?;
            if b.value.is_finite() {
                let r = [(0.0, yc - 0.32), (b.value, yc + 0.32)];
                plot.draw(&Rectangle::new(r, bar_color.filled()))?;
            } else {
                let (zx, zy) = plot.map_coordinate(&(0.0, yc));
                let style = (FONT, LABEL_FONT)
                    .into_font()
                    .color(&PALETTE[7])
                    .pos(Pos::new(HPos::Left, VPos::Center));
                root.draw(&Text::new("n/a", (zx + 6, zy), style))?;
            }
            if b.lo.is_finite() && b.hi.is_finite() {
                let (a, c) = (b.lo.min(b.hi), b.lo.max(b.hi));
                plot.draw(&PathElement::new([(a, yc), (c, yc)], error_style))?;
                for x in [a, c] {
                    let cap = [(x, yc - 0.14), (x, yc + 0.14)];
                    plot.draw(&PathElement::new(cap, error_style))?;
                }
            }
            if let Some(r) = b.reference.filter(|r| r.is_finite()) {
                diamond(root, plot.map_coordinate(&(r, yc)), 8, REFERENCE_COLOR)?;
            }
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------
// Rendering and encoding.

/// Registers DejaVu Sans as "sans-serif" once; every later call reports the
/// first call's outcome.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    ensure!(ok, "the bundled DejaVu Sans font could not be loaded");
    Ok(())
}

/// Bytes of a `w` x `h` RGB buffer, refusing empty and oversized images.
fn pixel_bytes(w: u32, h: u32) -> Result<usize> {
    ensure!(w > 0 && h > 0, "figure size {w}x{h} is empty");
    let n = u64::from(w) * u64::from(h);
    ensure!(
        n <= MAX_PIXELS,
        "figure size {w}x{h} is over the limit of {MAX_PIXELS} pixels"
    );
    Ok(n as usize * 3)
}

/// Draws on a white `w` x `h` image and returns it as PNG bytes.
fn render(w: u32, h: u32, draw: impl FnOnce(&Root<'_>) -> Result<()>) -> Result<Vec<u8>> {
    let buf = vec![255u8; pixel_bytes(w, h)?];
    render_on(buf, w, h, draw)
}

/// Draws on the RGB image `buf` (of `w` x `h`) and returns it as PNG bytes.
fn render_on(
    mut buf: Vec<u8>,
    w: u32,
    h: u32,
    draw: impl FnOnce(&Root<'_>) -> Result<()>,
) -> Result<Vec<u8>> {
    ensure_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root)?;
        root.present().context("finishing the figure")?;
    }
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
        .context("encoding the figure as PNG")?;
    Ok(out)
}

// ---------------------------------------------------------------------------
// Axis ranges.

/// Smallest and largest finite value, if any.
fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

fn merge(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.min(b.0), a.1.max(b.1))
}

fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some(merge(a, b)),
        (a, b) => a.or(b),
    }
}

/// `lo..hi` padded by `pad` of its span; a (nearly) empty range is widened
/// to ± 10 % of the value, or ± 0.5 if that is more.
fn linear_axis(lo: f64, hi: f64, pad: f64) -> Result<(f64, f64)> {
    let size = lo.abs().max(hi.abs());
    let (lo, hi) = if hi - lo <= size.max(1.0) * 1e-9 {
        let d = (size * 0.1).max(0.5);
        (lo - d, hi + d)
    } else {
        let p = (hi - lo) * pad;
        (lo - p, hi + p)
    };
    ensure!(
        lo.is_finite() && hi.is_finite() && lo < hi,
        "values too large to plot ({lo} .. {hi})"
    );
    Ok((lo, hi))
}

/// A value axis that includes 0 and starts there unless values are negative.
fn zero_based_axis(lo: f64, hi: f64) -> Result<(f64, f64)> {
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    let (a, b) = linear_axis(lo, hi, 0.05)?;
    Ok((if lo >= 0.0 { 0.0 } else { a }, b))
}

/// A log axis around positive `lo..hi`: a factor 1.15 of padding, or a factor
/// 2 either side of a single value.
fn log_axis(lo: f64, hi: f64) -> Result<(f64, f64)> {
    let (lo, hi) = if hi <= lo * (1.0 + 1e-9) {
        (lo / 2.0, hi * 2.0)
    } else {
        (lo / 1.15, hi * 1.15)
    };
    ensure!(
        lo > 0.0 && hi.is_finite() && lo < hi,
        "values cannot be shown on a log axis ({lo} .. {hi})"
    );
    Ok((lo, hi))
}

/// A tick label with at most 6 significant digits and no trailing zeros
/// ("450", "0.25", "1e-7"), so float noise and ".0" endings do not show.
fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 {
            "0".to_string()
        } else {
            v.to_string()
        };
    }
    if !(1e-6..1e9).contains(&a) {
        return format!("{v:e}");
    }
    let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// [`fmt_tick`] in the form plotters' label formatters take.
fn tick_label(v: &f64) -> String {
    fmt_tick(*v)
}

// ---------------------------------------------------------------------------
// Series data and drawing.

/// A series reduced to what can be drawn: runs of consecutive finite points
/// and band entries, in x order.
struct Prepared {
    runs: Vec<Vec<Pt>>,
    bands: Vec<Vec<(f64, f64, f64)>>,
}

impl Prepared {
    /// Keeps points with finite x accepted by `keep_x`, sorts them by x and
    /// splits them where y (or a band bound) is not finite.
    fn new(s: &Series, keep_x: &dyn Fn(f64) -> bool) -> Prepared {
        let keep = |x: f64| x.is_finite() && keep_x(x);
        let mut pts: Vec<Pt> = s.points.iter().copied().filter(|p| keep(p.0)).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut band: Vec<(f64, f64, f64)> = s
            .band
            .iter()
            .flatten()
            .filter(|b| keep(b.0))
            .map(|&(x, a, b)| {
                if a.is_finite() && b.is_finite() {
                    (x, a.min(b), a.max(b))
                } else {
                    (x, f64::NAN, f64::NAN)
                }
            })
            .collect();
        band.sort_by(|a, b| a.0.total_cmp(&b.0));
        Prepared {
            runs: split_runs(pts, |p| p.1.is_finite()),
            bands: split_runs(band, |b| b.1.is_finite()),
        }
    }

    fn is_empty(&self) -> bool {
        self.runs.is_empty() && self.bands.is_empty()
    }

    /// The series with y values limited to 1000 spans beyond the axis range
    /// `lo..hi`: far enough that clipped lines keep their direction, near
    /// enough that plotters' pixel arithmetic does not overflow.
    fn limited(&self, (lo, hi): (f64, f64)) -> Prepared {
        let m = (hi - lo) * 1000.0;
        let c = |y: f64| y.clamp(lo - m, hi + m);
        Prepared {
            runs: self
                .runs
                .iter()
                .map(|r| r.iter().map(|&(x, y)| (x, c(y))).collect())
                .collect(),
            bands: self
                .bands
                .iter()
                .map(|b| b.iter().map(|&(x, a, b)| (x, c(a), c(b))).collect())
                .collect(),
        }
    }

    fn has_band(&self) -> bool {
        !self.bands.is_empty()
    }

    fn x_extent(&self) -> Option<(f64, f64)> {
        let xs = self.runs.iter().flatten().map(|p| p.0);
        extent(xs.chain(self.bands.iter().flatten().map(|b| b.0)))
    }

    fn y_extent(&self) -> Option<(f64, f64)> {
        let ys = self.runs.iter().flatten().map(|p| p.1);
        let bs = self.bands.iter().flatten().flat_map(|b| [b.1, b.2]);
        extent(ys.chain(bs))
    }
}

/// Maximal runs of consecutive items that are `ok`.
fn split_runs<T>(items: Vec<T>, ok: impl Fn(&T) -> bool) -> Vec<Vec<T>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for item in items {
        if ok(&item) {
            cur.push(item);
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// What a line chart shows besides its x axis.
#[derive(Clone)]
struct LineChart<'s> {
    x_label: &'s str,
    y_label: &'s str,
    y: (f64, f64),
    series: Vec<(&'s Prepared, RGBColor)>,
    /// Points ringed in black (chosen actions).
    marks: Vec<Pt>,
    /// x tick labels, instead of [`fmt_tick`].
    x_fmt: Option<&'s dyn Fn(&f64) -> String>,
}

/// Draws a chart with axes, bands, lines and marks into `area`; `root` is the
/// whole image, on which clipped elements are drawn in pixel coordinates.
fn draw_line_chart<XS>(root: &Root<'_>, area: &Root<'_>, x: XS, spec: &LineChart) -> Result<()>
where
    XS: AsRangedCoord<Value = f64>,
    XS::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x, spec.y.0..spec.y.1)?;
    let mut mesh = styled_mesh!(chart);
    mesh.x_desc(spec.x_label).y_desc(spec.y_label);
    if let Some(f) = spec.x_fmt {
        mesh.x_label_formatter(f);
    }
    mesh.draw()?;
    let plot = chart.plotting_area();
    let series: Vec<(Prepared, RGBColor)> = spec
        .series
        .iter()
        .map(|&(p, c)| (p.limited(spec.y), c))
        .collect();
    for (p, c) in &series {
        draw_bands(root, plot, p, *c)?;
    }
    for (p, c) in &series {
        draw_lines(root, plot, p, *c)?;
    }
    let r = Rect::of(plot);
    for &m in &spec.marks {
        let c = to_f(plot.map_coordinate(&m));
        if r.contains(c) {
            root.draw(&Circle::new(px(c), 6, BLACK.stroke_width(2)))?;
        }
    }
    Ok(())
}

/// Fills the bands of `s`, clipped to the plotting area `plot`.
fn draw_bands<CT>(
    root: &Root<'_>,
    plot: &DrawingArea<BitMapBackend<'_>, CT>,
    s: &Prepared,
    color: RGBColor,
) -> Result<()>
where
    CT: CoordTranslate<From = Pt>,
{
    let r = Rect::of(plot);
    let map = |x: f64, y: f64| to_f(plot.map_coordinate(&(x, y)));
    for band in &s.bands {
        if let [(x, lo, hi)] = band[..] {
            if let Some((a, b)) = clip_segment(map(x, lo), map(x, hi), r) {
                draw_polyline(root, &[a, b], color.mix(0.5).stroke_width(LINE_WIDTH))?;
            }
            continue;
        }
        let mut poly: Vec<Pt> = band.iter().map(|&(x, _, hi)| map(x, hi)).collect();
        poly.extend(band.iter().rev().map(|&(x, lo, _)| map(x, lo)));
        let clipped: Vec<(i32, i32)> = clip_polygon(&poly, r).into_iter().map(px).collect();
        if clipped.len() >= 3 {
            root.draw(&Polygon::new(clipped, color.mix(BAND_ALPHA).filled()))?;
        }
    }
    Ok(())
}

/// Draws the lines of `s` (dots for isolated points), clipped to `plot`.
fn draw_lines<CT>(
    root: &Root<'_>,
    plot: &DrawingArea<BitMapBackend<'_>, CT>,
    s: &Prepared,
    color: RGBColor,
) -> Result<()>
where
    CT: CoordTranslate<From = Pt>,
{
    let r = Rect::of(plot);
    for run in &s.runs {
        let pts: Vec<Pt> = run.iter().map(|p| to_f(plot.map_coordinate(p))).collect();
        if let [p] = pts[..] {
            if r.contains(p) {
                root.draw(&Circle::new(px(p), 4, color.filled()))?;
            }
            continue;
        }
        for part in clip_polyline(&pts, r) {
            draw_polyline(root, &part, color.stroke_width(LINE_WIDTH))?;
        }
    }
    Ok(())
}

/// Draws a polyline in pixel coordinates, dropping repeated pixels (plotters
/// turns a zero-length segment of a wide line into a spike to the origin).
fn draw_polyline(root: &Root<'_>, pts: &[Pt], style: ShapeStyle) -> Result<()> {
    let mut px_pts: Vec<(i32, i32)> = pts.iter().map(|&p| px(p)).collect();
    px_pts.dedup();
    if px_pts.len() >= 2 {
        root.draw(&PathElement::new(px_pts, style))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Pixel geometry and clipping.

/// A rectangle in pixel coordinates, edges included.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    /// The pixel rectangle of a drawing area.
    fn of<CT: CoordTranslate>(area: &DrawingArea<BitMapBackend<'_>, CT>) -> Rect {
        let (xr, yr) = area.get_pixel_range();
        Rect {
            x0: f64::from(xr.start),
            y0: f64::from(yr.start),
            x1: f64::from(xr.end),
            y1: f64::from(yr.end),
        }
    }

    fn contains(&self, p: Pt) -> bool {
        (self.x0..=self.x1).contains(&p.0) && (self.y0..=self.y1).contains(&p.1)
    }

    fn grow(self, d: f64) -> Rect {
        Rect {
            x0: self.x0 - d,
            y0: self.y0 - d,
            x1: self.x1 + d,
            y1: self.y1 + d,
        }
    }
}

fn to_f((x, y): (i32, i32)) -> Pt {
    (f64::from(x), f64::from(y))
}

fn px((x, y): Pt) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

/// The part of segment `a`-`b` inside `r` (Liang-Barsky), if any.
fn clip_segment(a: Pt, b: Pt, r: Rect) -> Option<(Pt, Pt)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The visible pieces of a polyline inside `r`.
fn clip_polyline(pts: &[Pt], r: Rect) -> Vec<Vec<Pt>> {
    let near = |a: Pt, b: Pt| (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6;
    let mut out = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b)) => {
                if !cur.last().is_some_and(|&l| near(l, a)) {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// A polygon clipped to `r` (Sutherland-Hodgman; `r` is convex, the polygon
/// need not be).
fn clip_polygon(poly: &[Pt], r: Rect) -> Vec<Pt> {
    let at_x = |a: Pt, b: Pt, x: f64| (x, a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0));
    let at_y = |a: Pt, b: Pt, y: f64| (a.0 + (b.0 - a.0) * (y - a.1) / (b.1 - a.1), y);
    let p = clip_half(poly, |q| q.0 >= r.x0, |a, b| at_x(a, b, r.x0));
    let p = clip_half(&p, |q| q.0 <= r.x1, |a, b| at_x(a, b, r.x1));
    let p = clip_half(&p, |q| q.1 >= r.y0, |a, b| at_y(a, b, r.y0));
    clip_half(&p, |q| q.1 <= r.y1, |a, b| at_y(a, b, r.y1))
}

/// One Sutherland-Hodgman step: keeps the part of `poly` where `inside`.
fn clip_half(poly: &[Pt], inside: impl Fn(Pt) -> bool, cut: impl Fn(Pt, Pt) -> Pt) -> Vec<Pt> {
    let mut out = Vec::with_capacity(poly.len() + 4);
    for (i, &cur) in poly.iter().enumerate() {
        let prev = poly[(i + poly.len() - 1) % poly.len()];
        match (inside(prev), inside(cur)) {
            (true, true) => out.push(cur),
            (true, false) => out.push(cut(prev, cur)),
            (false, true) => {
                out.push(cut(prev, cur));
                out.push(cur);
            }
            (false, false) => {}
        }
    }
    out
}

/// A dotted outline of the `view` x `view` window around cell `p`, in an
/// image of `size` pixels where a cell is `scale` pixels wide.
fn dotted_square(root: &Root<'_>, p: IVec2, view: u32, scale: u32, size: (u32, u32)) -> Result<()> {
    if view == 0 {
        return Ok(());
    }
    let s = i64::from(scale);
    let half = i64::from(view / 2);
    let left = (i64::from(p.x) - half) * s;
    let top = (i64::from(p.y) - half) * s;
    let side = i64::from(view) * s;
    let (right, bottom) = (left + side - 1, top + side - 1);
    let t = if scale >= 6 { 2 } else { 1 };
    let dash = (s / 2).max(2);
    let (w, h) = (i64::from(size.0), i64::from(size.1));
    let fill = |x0: i64, y0: i64, x1: i64, y1: i64| -> Result<()> {
        let c = |v: i64, lim: i64| v.clamp(-1, lim + 1) as i32;
        let r = [(c(x0, w), c(y0, h)), (c(x1 + 1, w), c(y1 + 1, h))];
        root.draw(&Rectangle::new(r, VIEW_COLOR.filled()))?;
        Ok(())
    };
    for y in [top, bottom - t + 1] {
        if y + t > 0 && y < h {
            for (a, b) in dashes(left, right, dash, w) {
                fill(a, y, b, y + t - 1)?;
            }
        }
    }
    for x in [left, right - t + 1] {
        if x + t > 0 && x < w {
            for (a, b) in dashes(top, bottom, dash, h) {
                fill(x, a, x + t - 1, b)?;
            }
        }
    }
    Ok(())
}

/// Dashes of length `dash` with gaps of `dash` along `from..=to`, only those
/// meeting `0..limit`.
fn dashes(from: i64, to: i64, dash: i64, limit: i64) -> Vec<(i64, i64)> {
    let period = 2 * dash;
    let skip = if from < 0 { -from / period } else { 0 };
    let mut out = Vec::new();
    let mut a = from + skip * period;
    while a <= to && a < limit {
        out.push((a, (a + dash - 1).min(to)));
        a += period;
    }
    out
}

// ---------------------------------------------------------------------------
// Legend and title.

#[derive(Clone, Copy, Debug)]
enum Swatch {
    Line,
    LineBand,
    Ring,
    Diamond,
    Bar,
    ErrorBar,
}

struct LegendItem {
    label: String,
    color: RGBColor,
    swatch: Swatch,
}

impl LegendItem {
    fn line(label: &str, color: RGBColor, band: bool) -> LegendItem {
        let swatch = if band { Swatch::LineBand } else { Swatch::Line };
        LegendItem {
            label: label.to_string(),
            color,
            swatch,
        }
    }
}

/// Draws `title` and a legend (centred rows, wrapped to the width) across
/// the top of `area`; returns the area left below them.
fn header<'a>(area: &Root<'a>, title: &str, items: &[LegendItem]) -> Result<Root<'a>> {
    let (w, h) = area.dim_in_pixel();
    let font = (FONT, LEGEND_FONT).into_font();
    let mut widths = Vec::with_capacity(items.len());
    for it in items {
        let (tw, _) = font.box_size(&it.label)?;
        widths.push(SWATCH_W + 8 + tw as i32);
    }
    let rows = wrap(&widths, w as i32 - 20);
    let title_h = if title.is_empty() { 0 } else { TITLE_H };
    let top = title_h + rows.len() as u32 * LEGEND_ROW;
    let top = if top > 0 { top + 6 } else { 0 };
    ensure!(
        top <= h / 2,
        "the title and legend ({} rows) leave too little room for the chart",
        rows.len()
    );
    let (head, rest) = area.split_vertically(top);
    if !title.is_empty() {
        let style = (FONT, TITLE_FONT)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        head.draw(&Text::new(title.to_string(), (w as i32 / 2, 10), style))?;
    }
    for (r, row) in rows.iter().enumerate() {
        let total =
            row.iter().map(|&i| widths[i]).sum::<i32>() + LEGEND_GAP * (row.len() as i32 - 1);
        let mut x = (w as i32 - total) / 2;
        let yc = (title_h + r as u32 * LEGEND_ROW + LEGEND_ROW / 2 + 3) as i32;
        for &i in row {
            draw_swatch(&head, items[i].swatch, items[i].color, (x, yc))?;
            let style = font.color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
            head.draw(&Text::new(
                items[i].label.clone(),
                (x + SWATCH_W + 8, yc),
                style,
            ))?;
            x += widths[i] + LEGEND_GAP;
        }
    }
    Ok(rest)
}

/// Greedy rows of item indices whose widths (plus gaps) fit `max`.
fn wrap(widths: &[i32], max: i32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    for (i, &w) in widths.iter().enumerate() {
        match rows.last_mut() {
            Some(row) if used + LEGEND_GAP + w <= max => {
                row.push(i);
                used += LEGEND_GAP + w;
            }
            _ => {
                rows.push(vec![i]);
                used = w;
            }
        }
    }
    rows
}

/// A legend swatch starting at `x`, centred on `yc`.
fn draw_swatch(
    area: &Root<'_>,
    swatch: Swatch,
    color: RGBColor,
    (x, yc): (i32, i32),
) -> Result<()> {
    let line = [(x, yc), (x + SWATCH_W, yc)];
    match swatch {
        Swatch::Line => area.draw(&PathElement::new(line, color.stroke_width(LINE_WIDTH)))?,
        Swatch::LineBand => {
            let r = [(x, yc - 7), (x + SWATCH_W, yc + 7)];
            area.draw(&Rectangle::new(r, color.mix(BAND_ALPHA).filled()))?;
            area.draw(&PathElement::new(line, color.stroke_width(LINE_WIDTH)))?;
        }
        Swatch::Ring => {
            let c = (x + SWATCH_W / 2, yc);
            area.draw(&Circle::new(c, 6, color.stroke_width(2)))?;
        }
        Swatch::Diamond => diamond(area, (x + SWATCH_W / 2, yc), 8, color)?,
        Swatch::Bar => {
            let r = [(x + 4, yc - 7), (x + SWATCH_W - 4, yc + 7)];
            area.draw(&Rectangle::new(r, color.filled()))?;
        }
        Swatch::ErrorBar => {
            let style = color.stroke_width(2);
            let line = [(x + 2, yc), (x + SWATCH_W - 2, yc)];
            area.draw(&PathElement::new(line, style))?;
            for cx in [x + 2, x + SWATCH_W - 2] {
                area.draw(&PathElement::new([(cx, yc - 5), (cx, yc + 5)], style))?;
            }
        }
    }
    Ok(())
}

/// A filled diamond of half-diagonal `r` with a white outline, centred on `c`.
fn diamond(area: &Root<'_>, c: (i32, i32), r: i32, color: RGBColor) -> Result<()> {
    let pts = vec![
        (c.0, c.1 - r),
        (c.0 + r, c.1),
        (c.0, c.1 + r),
        (c.0 - r, c.1),
    ];
    area.draw(&Polygon::new(pts.clone(), color.filled()))?;
    let mut outline = pts;
    outline.push(outline[0]);
    area.draw(&PathElement::new(outline, WHITE.stroke_width(1)))?;
    Ok(())
}

/// Bar labels that fit `max` pixels: the largest font size from
/// [`LABEL_FONT`] down to 11 at which the longest fits, and at 11 labels cut
/// with "…" until they fit.
fn fit_labels<'l>(labels: impl Iterator<Item = &'l str>, max: u32) -> Result<(u32, Vec<String>)> {
    let labels: Vec<&str> = labels.collect();
    for size in (11..=LABEL_FONT).rev() {
        let font = (FONT, size).into_font();
        let mut widest = 0;
        for l in &labels {
            widest = widest.max(font.box_size(l)?.0);
        }
        if widest <= max || size == 11 {
            let mut out = Vec::with_capacity(labels.len());
            for l in &labels {
                let mut s = l.to_string();
                let mut chars: Vec<char> = l.chars().collect();
                while font.box_size(&s)?.0 > max && !chars.is_empty() {
                    chars.pop();
                    s = chars.iter().collect::<String>() + "…";
                }
                out.push(s);
            }
            return Ok((size, out));
        }
    }
    unreachable!("the loop returns at size 11")
}

#[cfg(test)]
mod tests {
    use super::*;
    use worldgen::{Cell, World};

    fn decode(png: &[u8]) -> image::RgbImage {
        image::load_from_memory(png)
            .expect("the figure is a valid PNG")
            .to_rgb8()
    }

    fn near(p: &image::Rgb<u8>, c: RGBColor, tol: i32) -> bool {
        let d = |a: u8, b: u8| (i32::from(a) - i32::from(b)).abs();
        d(p[0], c.0) <= tol && d(p[1], c.1) <= tol && d(p[2], c.2) <= tol
    }

    fn count(img: &image::RgbImage, c: RGBColor, tol: i32) -> usize {
        img.pixels().filter(|p| near(p, c, tol)).count()
    }

    fn series(label: &str, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.to_string(),
            points,
            band: None,
        }
    }

    /// A rising success curve with a band, and a falling steps curve.
    fn curves() -> (Series, Series) {
        let xs: Vec<f64> = (0..=50).map(|i| f64::from(i) * 20.0).collect();
        let succ: Vec<(f64, f64)> = xs
            .iter()
            .map(|&x| (x, 0.9 * (1.0 - (-x / 200.0).exp())))
            .collect();
        let band = succ.iter().map(|&(x, y)| (x, y - 0.12, y + 0.12)).collect();
        let steps = xs
            .iter()
            .map(|&x| (x, 45.0 + 400.0 * (-x / 150.0).exp()))
            .collect();
        let mut left = series("success", succ);
        left.band = Some(band);
        (left, series("steps", steps))
    }

    #[test]
    fn learning_curve_draws_both_series_and_text() {
        let (left, right) = curves();
        let img = decode(&learning_curve("best agent", &left, Some(&right)).unwrap());
        assert_eq!(img.dimensions(), CHART_SIZE);
        assert!(count(&img, PALETTE[0], 20) > 300, "success line missing");
        assert!(count(&img, PALETTE[1], 20) > 300, "steps line missing");
        // band fill: the line colour at 20 % over white
        let band = RGBColor(210, 228, 240);
        assert!(count(&img, band, 6) > 2000, "success band missing");
        // the title is text in the top rows
        let dark = (0..img.width())
            .flat_map(|x| (0..30).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y)[0] < 100)
            .count();
        assert!(dark > 50, "title text missing ({dark} dark pixels)");
    }

    #[test]
    fn learning_curve_clips_values_outside_success_range() {
        // a band up to 5 and down to -5 must stay inside the plotting area:
        // the top 60 rows (title and legend) have no band-coloured pixels
        // away from the centred legend swatch.
        let pts: Vec<(f64, f64)> = (0..20).map(|i| (f64::from(i), 0.5)).collect();
        let mut s = series("s", pts.clone());
        s.band = Some(pts.iter().map(|&(x, _)| (x, -5.0, 5.0)).collect());
        let img = decode(&learning_curve("", &s, None).unwrap());
        let band = RGBColor(210, 228, 240);
        for y in 0..img.height() {
            for x in 0..60 {
                assert!(
                    !near(img.get_pixel(x, y), band, 6),
                    "band leaked to ({x}, {y})"
                );
            }
        }
        assert!(count(&img, band, 6) > 10_000);
    }

    #[test]
    fn learning_curve_degenerate_inputs() {
        let empty = series("e", vec![]);
        assert!(learning_curve("t", &empty, None).is_err());
        let nan = series("n", vec![(0.0, f64::NAN), (1.0, f64::NAN)]);
        assert!(learning_curve("t", &nan, None).is_err());
        let one = series("one", vec![(5.0, 0.5)]);
        assert!(learning_curve("t", &one, Some(&empty)).is_err());
        let img = decode(&learning_curve("t", &one, Some(&one)).unwrap());
        assert!(count(&img, PALETTE[0], 10) > 10, "a single point is a dot");
        let flat = series(
            "flat",
            vec![(0.0, 1.0), (1.0, 1.0), (2.0, f64::NAN), (3.0, 1.0)],
        );
        let steps = series("steps", vec![(0.0, 0.0), (3.0, 0.0)]);
        learning_curve("t", &flat, Some(&steps)).unwrap();
        let wild = series(
            "wild",
            vec![
                (f64::NAN, 1.0),
                (f64::INFINITY, 0.5),
                (1.0, -1e300),
                (2.0, 1e300),
            ],
        );
        learning_curve("t", &wild, Some(&wild)).unwrap();
        // values spanning the whole f64 range cannot get an axis
        let huge = series("huge", vec![(-f64::MAX, 0.5), (f64::MAX, 0.5)]);
        assert!(learning_curve("t", &huge, None).is_err());
        let huge_steps = series("steps", vec![(0.0, -f64::MAX), (1.0, f64::MAX)]);
        assert!(learning_curve("t", &one, Some(&huge_steps)).is_err());
    }

    #[test]
    fn multi_line_log_x_and_clipping() {
        let xs = [1.0, 3.0, 10.0, 30.0, 100.0, 1000.0];
        let train = series("train", xs.iter().map(|&x| (x, 0.95)).collect());
        let mut held = series(
            "held-out",
            xs.iter().map(|&x| (x, 0.2 + 0.1 * f64::log10(x))).collect(),
        );
        held.band = Some(xs.iter().map(|&x| (x, 0.0, 0.6 + 0.1 * x)).collect());
        // a point at x = 0 cannot be shown on a log axis and is skipped
        held.points.push((0.0, 0.3));
        let png = multi_line(
            "generalization",
            "training worlds",
            "success",
            &[train, held],
            true,
            Some((0.0, 1.0)),
        )
        .unwrap();
        let img = decode(&png);
        assert_eq!(img.dimensions(), CHART_SIZE);
        assert!(count(&img, PALETTE[0], 20) > 300);
        assert!(count(&img, PALETTE[1], 20) > 300);
    }

    #[test]
    fn multi_line_degenerate_inputs() {
        assert!(multi_line("t", "x", "y", &[], false, None).is_err());
        let nan = series("n", vec![(1.0, f64::NAN)]);
        assert!(multi_line("t", "x", "y", std::slice::from_ref(&nan), false, None).is_err());
        let neg = series("neg", vec![(-1.0, 0.5), (0.0, 0.7)]);
        assert!(multi_line("t", "x", "y", std::slice::from_ref(&neg), true, None).is_err());
        multi_line("t", "x", "y", std::slice::from_ref(&neg), false, None).unwrap();
        let one = series("one", vec![(10.0, 3.0)]);
        multi_line("t", "x", "y", &[one.clone(), nan], true, None).unwrap();
        multi_line("", "", "", std::slice::from_ref(&one), false, None).unwrap();
        assert!(multi_line(
            "t",
            "x",
            "y",
            std::slice::from_ref(&one),
            false,
            Some((1.0, 1.0))
        )
        .is_err());
        assert!(multi_line(
            "t",
            "x",
            "y",
            std::slice::from_ref(&one),
            false,
            Some((0.0, f64::NAN))
        )
        .is_err());
        // a legend too big for the figure is an error, not a squashed chart
        let many: Vec<Series> = (0..200)
            .map(|i| series(&format!("configuration {i}"), vec![(0.0, 0.0)]))
            .collect();
        assert!(multi_line("t", "x", "y", &many, false, None).is_err());
    }

    /// A 20 x 12 world: a path along row 6 from x = 2 to 17, target at 17.
    fn line_world() -> World {
        let mut w = World::blank(20, 12).unwrap();
        for x in 2..=17 {
            w.set(IVec2::new(x, 6), Cell::Path);
        }
        w.set(IVec2::new(17, 6), Cell::Target);
        w
    }

    #[test]
    fn path_figure_shows_world_dots_and_views() {
        let world = line_world();
        let scale = 8;
        let path: Vec<IVec2> = (3..=10).map(|x| IVec2::new(x, 6)).collect();
        let png = path_figure(&world, &path, &[IVec2::new(5, 6)], 5, scale).unwrap();
        let img = decode(&png);
        assert_eq!(img.dimensions(), (20 * scale, 12 * scale));
        let block = |p: IVec2, c: RGBColor| {
            let s = scale as i32;
            (p.y * s..p.y * s + s)
                .flat_map(|y| (p.x * s..p.x * s + s).map(move |x| (x, y)))
                .filter(|&(x, y)| near(img.get_pixel(x as u32, y as u32), c, 0))
                .count()
        };
        assert!(block(path[0], START_COLOR) > 20, "green start dot");
        assert!(block(*path.last().unwrap(), END_COLOR) > 20, "red end dot");
        assert_eq!(
            block(IVec2::new(17, 6), RGBColor(255, 255, 255)),
            64,
            "white target"
        );
        // the world's own path level (150 for a World::blank)
        assert_eq!(
            block(IVec2::new(14, 6), RGBColor(150, 150, 150)),
            64,
            "gray path"
        );
        assert_eq!(block(IVec2::new(1, 1), BLACK), 64, "black background");
        assert!(block(IVec2::new(7, 6), PATH_COLOR) > 5, "path line");
        // the view window of (5, 6) spans cells 3..=7 and rows 4..=8: its
        // outline crosses the top-left corner cell and not the inner cells
        assert!(block(IVec2::new(3, 4), VIEW_COLOR) > 0, "view outline");
        assert_eq!(block(IVec2::new(5, 5), VIEW_COLOR), 0);
    }

    #[test]
    fn path_figure_degenerate_inputs() {
        let world = line_world();
        assert!(path_figure(&world, &[], &[], 5, 0).is_err());
        assert!(path_figure(&world, &[], &[], 5, 1 << 20).is_err());
        let img = decode(&path_figure(&world, &[], &[], 0, 1).unwrap());
        assert_eq!(img.dimensions(), (20, 12));
        // off the map by one step, and absurdly far
        let off: Vec<IVec2> = (-1..=3).rev().map(|x| IVec2::new(x, 6)).collect();
        let far = [
            IVec2::new(19, 11),
            IVec2::new(i32::MAX, i32::MIN),
            IVec2::new(-1, 12),
        ];
        let img = decode(&path_figure(&world, &off, &off, 7, 6).unwrap());
        assert!(count(&img, END_COLOR, 0) > 5, "half of the end dot shows");
        path_figure(&world, &far, &far, 4, 3).unwrap();
        path_figure(&world, &far, &[IVec2::ZERO], u32::MAX, 3).unwrap();
        path_figure(&world, &[IVec2::new(3, 6)], &[], 5, 4).unwrap();
    }

    #[test]
    fn start_map_colours_each_start_by_its_rate_over_the_world() {
        let world = line_world();
        let scale = 8;
        let starts = [IVec2::new(3, 6), IVec2::new(5, 4), IVec2::new(9, 8)];
        let png = start_map_figure(&world, &starts, &[1.0, 0.0, f64::NAN], "t", scale).unwrap();
        let img = decode(&png);
        // at least 420 wide; the map is centred under a 96-pixel header
        assert_eq!(img.dimensions(), (420, 96 + 12 * scale));
        let x0 = (420 - 20 * scale as i32) / 2;
        let at = |p: IVec2, dx: i32, dy: i32| {
            *img.get_pixel((x0 + p.x * 8 + dx) as u32, (96 + p.y * 8 + dy) as u32)
        };
        // a path start: green border, gray centre; an off-path start: red all over
        assert!(near(&at(starts[0], 0, 0), success_color(1.0), 0));
        assert!(near(&at(starts[0], 4, 4), RGBColor(128, 128, 128), 0));
        assert!(near(&at(starts[1], 0, 0), success_color(0.0), 0));
        assert!(near(&at(starts[1], 4, 4), success_color(0.0), 0));
        // no rate: the cell stays background; other cells keep the world's levels
        assert!(near(&at(starts[2], 4, 4), BLACK, 0));
        assert!(near(
            &at(IVec2::new(17, 6), 4, 4),
            RGBColor(255, 255, 255),
            0
        ));
        assert!(near(
            &at(IVec2::new(12, 6), 4, 4),
            RGBColor(150, 150, 150),
            0
        ));
        assert!(near(&at(IVec2::new(1, 1), 4, 4), BLACK, 0));
    }

    #[test]
    fn success_colour_runs_red_yellow_green() {
        let check = |rate: f64, want: RGBColor| assert_eq!(success_color(rate), want, "{rate}");
        check(0.0, RGBColor(215, 48, 39));
        check(0.5, RGBColor(254, 224, 139));
        check(1.0, RGBColor(26, 152, 80));
        check(-3.0, RGBColor(215, 48, 39));
        check(7.0, RGBColor(26, 152, 80));
        check(0.25, RGBColor(235, 136, 89));
    }

    #[test]
    fn start_map_degenerate_inputs() {
        let world = line_world();
        let p = [IVec2::new(3, 6)];
        assert!(start_map_figure(&world, &p, &[0.5], "t", 0).is_err());
        assert!(start_map_figure(&world, &p, &[0.5, 0.5], "t", 4).is_err());
        assert!(start_map_figure(&world, &[], &[], "t", 4).is_err());
        assert!(start_map_figure(&world, &[IVec2::new(20, 0)], &[0.5], "t", 4).is_err());
        assert!(start_map_figure(&world, &p, &[0.5], "t", 1 << 20).is_err());
    }

    #[test]
    fn qvalue_figure_draws_panels() {
        let q: Vec<[f32; 4]> = (0..30)
            .map(|t| {
                let b = t as f32 / 30.0;
                [b, b * 0.8, b * 0.5 - 0.1, b * 0.9 + 0.02]
            })
            .collect();
        let actions: Vec<usize> = (0..30).map(|t| if t % 7 == 3 { 2 } else { 0 }).collect();
        let img = decode(&qvalue_figure(&q, &actions).unwrap());
        assert_eq!(img.dimensions(), QVALUE_SIZE);
        for c in &PALETTE[..4] {
            assert!(count(&img, *c, 20) > 100, "action line {c:?}");
        }
        assert!(count(&img, RANK_COLORS[0], 10) > 100, "best line");
    }

    #[test]
    fn qvalue_figure_degenerate_inputs() {
        assert!(qvalue_figure(&[], &[]).is_err());
        assert!(qvalue_figure(&[[0.0; 4]], &[0, 1]).is_err());
        assert!(qvalue_figure(&[[0.0; 4]], &[4]).is_err());
        assert!(qvalue_figure(&[[f32::NAN; 4]], &[0]).is_err());
        qvalue_figure(&[[0.5; 4]], &[1]).unwrap();
        qvalue_figure(&[[1.0, f32::NAN, 0.0, f32::INFINITY], [0.0; 4]], &[1]).unwrap();
        qvalue_figure(&[[f32::MAX, f32::MIN, 0.0, 1.0]; 3], &[]).unwrap();
    }

    #[test]
    fn bar_chart_draws_bars_and_references() {
        let bars: Vec<Bar> = [
            ("replay + a.h.", 0.03, 0.50),
            ("replay", 0.46, 0.63),
            ("prop. replay", 0.38, 0.72),
            (
                "prop. replay + a.h. + regularization 1e-4, the best agent of the report",
                0.67,
                0.91,
            ),
        ]
        .iter()
        .map(|&(l, v, r)| Bar {
            label: l.to_string(),
            value: v,
            lo: v - 0.12,
            hi: v + 0.12,
            reference: Some(r),
        })
        .collect();
        let img = decode(&bar_chart("Table I", "success", &bars).unwrap());
        assert_eq!(img.dimensions(), (900, 300));
        assert!(count(&img, PALETTE[0], 0) > 4 * 500, "bars");
        assert!(
            count(&img, REFERENCE_COLOR, 0) > 4 * 60,
            "reference diamonds"
        );
    }

    #[test]
    fn bar_chart_degenerate_inputs() {
        assert!(bar_chart("t", "y", &[]).is_err());
        let bar = |v: f64, lo: f64, hi: f64, r: Option<f64>| Bar {
            label: "x".repeat(300),
            value: v,
            lo,
            hi,
            reference: r,
        };
        bar_chart(
            "t",
            "y",
            &[bar(f64::NAN, f64::NAN, f64::NAN, Some(f64::NAN))],
        )
        .unwrap();
        bar_chart("t", "y", &[bar(0.0, 0.0, 0.0, None)]).unwrap();
        bar_chart(
            "t",
            "y",
            &[bar(-2.0, 1.0, -3.0, Some(5.0)), bar(1.0, 0.5, 1.5, None)],
        )
        .unwrap();
        let many: Vec<Bar> = (0..101).map(|_| bar(1.0, 1.0, 1.0, None)).collect();
        assert!(bar_chart("t", "y", &many).is_err());
    }
}
