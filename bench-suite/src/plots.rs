//! Figures for the benchmark report, drawn once as SVG (plotters'
//! `SVGBackend`) and rasterized to PNG from that same SVG (resvg), so both
//! files show exactly the same drawing.
//!
//! * [`learning_curve`]: Fig. 4, success (top panel) and steps (bottom
//!   panel) against the training episode, each a mean line with its band.
//! * [`multi_line`]: several [`Series`] on one chart, optionally with a
//!   logarithmic x axis (configuration comparisons, generalization curves).
//! * [`path_figure`]: Fig. 5a, the world with the agent's path over it, start
//!   and end markers, dotted view windows and step numbers every k-th step.
//! * [`qvalue_figure`]: Fig. 5b, the four Q-values at each step as lines, the
//!   chosen action as small dots, and a strip of the actions' rank order.
//! * [`start_map_figure`]: the world with every start coloured by its success
//!   rate (viridis), with axes and a colour bar.
//! * [`bar_chart`]: one horizontal [`Bar`] per configuration with an error bar
//!   and an optional marker for the report's value.
//!
//! Every function returns a [`Figure`] (SVG text and PNG bytes) and never
//! touches the file system; [`Figure::save`] writes both atomically. Text is
//! laid out with the bundled DejaVu Sans (registered as `"sans-serif"`; the
//! machine has no system fonts) and is real `<text>` in the SVG; the PNG
//! renders it with the same font, shaped and kerned by resvg. (plotters' own
//! bitmap text drops each glyph's left side bearing, which spaced letters
//! unevenly: "su ccess".) Lines use the Okabe-Ito palette ([`OKABE_ITO`]),
//! maps viridis ([`map_color`]). Values that are not finite are skipped (a
//! line breaks there); values beyond an axis range are drawn at its edge;
//! inputs with nothing drawable give an `Err`.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{bail, ensure, Context, Result};
use glam::IVec2;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use resvg::{tiny_skia, usvg};
use serde::{Deserialize, Serialize};

/// A drawn figure: the same drawing as SVG text and as an RGB PNG.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Figure {
    /// The SVG document (text as `<text>` elements in `sans-serif`).
    pub svg: String,
    /// The PNG bytes, rasterized from `svg`.
    pub png: Vec<u8>,
    /// Width and height in pixels (of both).
    pub size: (u32, u32),
}

impl Figure {
    /// Writes the PNG to `png_path` and the SVG beside it (same name, `.svg`),
    /// each atomically (temporary file and rename).
    pub fn save(&self, png_path: &Path) -> Result<()> {
        let svg_path = png_path.with_extension("svg");
        for (p, bytes) in [(png_path, &self.png[..]), (&svg_path, self.svg.as_bytes())] {
            pathsearch_cli::write_atomic(p, bytes)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        Ok(())
    }
}

/// How a [`Series`] is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stroke {
    /// A solid line.
    #[default]
    Solid,
    /// A dashed line (10 px dashes, 6 px gaps).
    Dashed,
    /// A dotted line (2 px dots, 4 px gaps).
    Dotted,
    /// A line of long dashes (20 px dashes, 5 px gaps).
    LongDash,
    /// No line: a hollow triangle at each point.
    Marker,
}

/// One line of a chart, with an optional shaded band around it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend label of the line.
    pub label: String,
    /// `(x, y)` points; drawn in x order, breaking the line at non-finite y.
    pub points: Vec<(f64, f64)>,
    /// Optional band as `(x, lo, hi)`, e.g. a 95% bootstrap interval; drawn
    /// in x order, breaking at non-finite bounds (`lo > hi` is swapped).
    pub band: Option<Vec<(f64, f64, f64)>>,
    /// Legend label of the band (its own entry, saying what the band is);
    /// `None` gives the band no entry of its own.
    #[serde(default)]
    pub band_label: Option<String>,
    /// Index into the line colours ([`line_color`]); `None` takes the
    /// series' position in the chart.
    #[serde(default)]
    pub color: Option<usize>,
    /// Line style.
    #[serde(default)]
    pub stroke: Stroke,
}

/// One bar of [`bar_chart`]: a measured value, its error bar and, optionally,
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

/// The Okabe-Ito colour-blind-safe palette (Okabe & Ito 2008, "Color
/// Universal Design"), in its published order, as 8-bit sRGB.
pub const OKABE_ITO: [(&str, RGBColor); 8] = [
    ("black", RGBColor(0x00, 0x00, 0x00)),
    ("orange", RGBColor(0xE6, 0x9F, 0x00)),
    ("sky blue", RGBColor(0x56, 0xB4, 0xE9)),
    ("bluish green", RGBColor(0x00, 0x9E, 0x73)),
    ("yellow", RGBColor(0xF0, 0xE4, 0x42)),
    ("blue", RGBColor(0x00, 0x72, 0xB2)),
    ("vermillion", RGBColor(0xD5, 0x5E, 0x00)),
    ("reddish purple", RGBColor(0xCC, 0x79, 0xA7)),
];

/// The order lines take colours from [`OKABE_ITO`]: blue, orange, bluish
/// green, vermillion, reddish purple, sky blue, black, yellow (the yellow,
/// weakest on white, last).
const LINE_ORDER: [usize; 8] = [5, 1, 3, 6, 7, 2, 0, 4];

/// The colour of line `i` (cycling through the 8 Okabe-Ito colours).
pub fn line_color(i: usize) -> RGBColor {
    OKABE_ITO[LINE_ORDER[i % LINE_ORDER.len()]].1
}

/// The viridis colour of a rate in [0, 1] (clamped; not finite is 0), from
/// the `colorous` crate's table of matplotlib's viridis.
pub fn map_color(rate: f64) -> RGBColor {
    let r = if rate.is_finite() {
        rate.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = colorous::VIRIDIS.eval_continuous(r);
    RGBColor(c.r, c.g, c.b)
}

/// Mean over seeds at each x with a 95% bootstrap interval of that mean
/// (2000 resamples of the seeds with replacement, [`crate::stats`], each x
/// seeded with `seed + index`): returns the line and its band. Non-finite
/// values are left out; an x with no value is skipped.
pub fn bootstrap_mean(per_x: &[(f64, Vec<f64>)], seed: u64) -> (Vec<Pt>, Vec<(f64, f64, f64)>) {
    let mean = |v: &[f64]| pathsearch_stats::mean_std(v).0;
    let mut line = Vec::new();
    let mut band = Vec::new();
    for (i, (x, values)) in per_x.iter().enumerate() {
        let v: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if v.is_empty() {
            continue;
        }
        let (lo, hi) = pathsearch_stats::stratified_bootstrap_ci(
            std::slice::from_ref(&v),
            mean,
            seed.wrapping_add(i as u64),
        );
        line.push((*x, mean(&v)));
        band.push((*x, lo, hi));
    }
    (line, band)
}

/// The legend label of a band from [`bootstrap_mean`] over `n` seeds.
pub fn bootstrap_label(n: usize) -> String {
    format!(
        "95% bootstrap CI of the mean over {n} seed{}",
        if n == 1 { "" } else { "s" }
    )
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
const BAND_ALPHA: f64 = 0.25;
const CHART_SIZE: (u32, u32) = (900, 500);
const CURVE_SIZE: (u32, u32) = (900, 640);
const QVALUE_SIZE: (u32, u32) = (900, 560);
const MAX_PIXELS: u64 = 64 * 1024 * 1024;
const MAX_BARS: usize = 100;
/// Margin around a chart and the sizes of its label areas, in pixels.
const MARGIN: u32 = 12;
const X_AREA: u32 = 48;
const Y_AREA: u32 = 78;

const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
const GRID_LIGHT: RGBColor = RGBColor(240, 240, 240);
const REFERENCE_COLOR: RGBColor = RGBColor(20, 20, 20);
const MUTED: RGBColor = RGBColor(110, 110, 110);
/// Map figures: background, path and target cells.
const MAP_BACKGROUND: RGBColor = RGBColor(0, 0, 0);
const MAP_PATH: RGBColor = RGBColor(150, 150, 150);
const MAP_TARGET: RGBColor = RGBColor(255, 255, 255);
const START_MAP_BACKGROUND: RGBColor = RGBColor(235, 235, 235);
const START_MAP_TARGET: RGBColor = RGBColor(0, 0, 0);
/// Fig. 5a colours (Okabe-Ito: orange path, sky blue views, bluish green
/// start, vermillion end).
const PATH_COLOR: RGBColor = OKABE_ITO[1].1;
const VIEW_COLOR: RGBColor = OKABE_ITO[2].1;
const START_COLOR: RGBColor = OKABE_ITO[3].1;
const END_COLOR: RGBColor = OKABE_ITO[6].1;
/// The agent's actions by index (`worldgen::task::Action`).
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

/// The drawing area every figure is drawn on (SVG, rasterized by [`render`]).
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// A point `(x, y)`.
pub type Pt = (f64, f64);

/// Fig. 4: two panels over a shared episode axis, 900 x 640: `success` on
/// top (axis fixed to 0..1) and, when given, `steps` below (axis from 0, or
/// below for negative values, fitted to the data). Each series is a line
/// with its band shaded; the legend above the panels gives each line and
/// band its entry ([`Series::band_label`]).
///
/// Degenerate input: a series with no finite point (empty, or all NaN) is an
/// `Err`; a single point is drawn as a dot; a single x value gets an x range
/// of ± 0.5 (or ± 10 %) around it; values beyond an axis are drawn at its
/// edge.
pub fn learning_curve(
    title: &str,
    x_label: &str,
    success: &Series,
    steps: Option<&Series>,
) -> Result<Figure> {
    let top = Prepared::new(success, &|_| true);
    ensure!(
        !top.is_empty(),
        "learning_curve: series {:?} has no finite point",
        success.label
    );
    let bottom = match steps {
        Some(s) => {
            let p = Prepared::new(s, &|_| true);
            ensure!(
                !p.is_empty(),
                "learning_curve: steps series {:?} has no finite point",
                s.label
            );
            Some((s, p))
        }
        None => None,
    };
    let (x0, x1) = union(top.x_extent(), bottom.as_ref().and_then(|b| b.1.x_extent()))
        .context("learning_curve: no finite x")?;
    let x = linear_axis(x0, x1, 0.0)?;
    let mut items = legend_items(success, 0, &top);
    if let Some((s, p)) = &bottom {
        items.extend(legend_items(s, 1, p));
    }
    let top_chart = LineChart {
        x_label: if bottom.is_some() { "" } else { x_label },
        y_label: "success",
        y: (0.0, 1.0),
        series: vec![(top.limited((0.0, 1.0)), line_color(0), Stroke::Solid)],
        marks: Vec::new(),
        x_fmt: None,
        hide_x_labels: bottom.is_some(),
    };
    let bottom_chart = match &bottom {
        Some((_, p)) => {
            let (lo, hi) = p.y_extent().context("learning_curve: no finite steps")?;
            let y = zero_based_axis(lo, hi)?;
            Some(LineChart {
                x_label,
                y_label: "steps",
                y,
                series: vec![(p.limited(y), line_color(1), Stroke::Solid)],
                hide_x_labels: false,
                ..top_chart.clone()
            })
        }
        None => None,
    };
    let (w, h) = if bottom.is_some() {
        CURVE_SIZE
    } else {
        CHART_SIZE
    };
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        match &bottom_chart {
            Some(b) => {
                let (_, ah) = area.dim_in_pixel();
                let (upper, lower) = area.split_vertically(ah * 11 / 20);
                draw_line_chart(&upper, x.0..x.1, &top_chart)?;
                draw_line_chart(&lower, x.0..x.1, b)
            }
            None => draw_line_chart(&area, x.0..x.1, &top_chart),
        }
    })
}

/// Several lines with their bands and a legend above the chart, 900 x 500.
/// With `log_x` the x axis is logarithmic (e.g. number of training worlds);
/// `y_range` fixes the y axis (values beyond it are drawn at its edge),
/// otherwise it fits the data with 5 % padding. Each series takes the
/// colour [`Series::color`] (default: its position) and stroke
/// [`Series::stroke`].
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
) -> Result<Figure> {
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
    let mut items = Vec::new();
    for (i, (s, p)) in series.iter().zip(&prepared).enumerate() {
        items.extend(legend_items(s, i, p));
    }
    let spec = LineChart {
        x_label,
        y_label,
        y,
        series: series
            .iter()
            .zip(&prepared)
            .enumerate()
            .map(|(i, (s, p))| (p.limited(y), line_color(s.color.unwrap_or(i)), s.stroke))
            .collect(),
        marks: Vec::new(),
        x_fmt: None,
        hide_x_labels: false,
    };
    // 900 x 500 up to two legend rows; the chart keeps its height beyond
    let w = CHART_SIZE.0;
    let h = (CHART_SIZE.1 - TITLE_H - 6 - 2 * LEGEND_ROW) + header_height("x", &items, w)?;
    let h = h.max(CHART_SIZE.1);
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        if log_x {
            let (a, b) = log_axis(x0, x1)?;
            draw_line_chart(&area, (a..b).log_scale(), &spec)
        } else {
            let (a, b) = linear_axis(x0, x1, 0.0)?;
            draw_line_chart(&area, a..b, &spec)
        }
    })
}

/// The size of a map figure's chart around a `ww` x `wh` world at `scale`
/// pixels a cell: the plotting area is exactly the map.
fn map_chart_size(ww: u32, wh: u32, scale: u32) -> Result<(u32, u32)> {
    let big = || format!("the map ({ww} x {wh}) at scale {scale} is too large");
    let w = ww.checked_mul(scale).with_context(big)?;
    let h = wh.checked_mul(scale).with_context(big)?;
    let w = w.checked_add(2 * MARGIN + Y_AREA - 20).with_context(big)?;
    let h = h.checked_add(2 * MARGIN + X_AREA).with_context(big)?;
    pixel_bytes(w, h)?;
    Ok((w, h))
}

/// Draws the cells of `world` (other than the background, drawn as one
/// rectangle) as rectangles in map coordinates, merging runs of equal cells
/// in a row; `color` gives each cell's colour (`None`: background).
fn draw_cells(
    plot: &MapPlot<'_>,
    world: &worldgen::World,
    background: RGBColor,
    color: &dyn Fn(worldgen::Cell) -> Option<RGBColor>,
) -> Result<()> {
    let (ww, wh) = (f64::from(world.width()), f64::from(world.height()));
    plot.draw(&Rectangle::new([(0.0, 0.0), (ww, wh)], background.filled()))?;
    if world.width() == 0 {
        return Ok(());
    }
    for (y, row) in world.cells().chunks(world.width() as usize).enumerate() {
        let mut x = 0;
        while x < row.len() {
            let mut end = x + 1;
            while end < row.len() && row[end] == row[x] {
                end += 1;
            }
            if let Some(c) = color(row[x]) {
                let (y0, y1) = (wh - y as f64, wh - y as f64 - 1.0);
                let r = [(x as f64, y0), (end as f64, y1)];
                plot.draw(&Rectangle::new(r, c.filled()))?;
            }
            x = end;
        }
    }
    Ok(())
}

/// A chart whose plotting area is the map (x right, y down, 1 unit a cell),
/// with pixel axes labelled "x" and "y".
fn map_chart<'a, 'b>(
    area: &'a Area<'b>,
    world: &worldgen::World,
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    let (ww, wh) = (f64::from(world.width()), f64::from(world.height()));
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA - 20)
        .build_cartesian_2d(0.0..ww.max(1.0), 0.0..wh.max(1.0))?;
    // y grows downwards, as in the world's pixels
    let flip = move |v: &f64| fmt_tick(wh - v);
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style((FONT, LABEL_FONT))
        .axis_desc_style((FONT, DESC_FONT))
        .x_label_formatter(&tick_label)
        .y_label_formatter(&flip)
        .x_desc("x (pixels)")
        .y_desc("y (pixels)")
        .draw()?;
    Ok(chart)
}

/// The centre of cell `p` in map-chart coordinates, kept inside the map.
fn cell_centre(p: IVec2, world: &worldgen::World) -> Pt {
    let (ww, wh) = (f64::from(world.width()), f64::from(world.height()));
    let x = (f64::from(p.x) + 0.5).clamp(0.0, ww);
    let y = (f64::from(p.y) + 0.5).clamp(0.0, wh);
    (x, wh - y)
}

/// Fig. 5a: `world` (background black, path gray, target white; `scale`
/// pixels a cell, with pixel axes) with the agent's `path` as an orange line
/// through the cell centres, a bluish green circle at the start, a
/// vermillion square at the end, and at step 0, every `every`-th step and
/// the last step a dotted sky blue outline of the `view` x `view` window
/// centred there (for an even `view`, the window starts `view / 2` before
/// the position) and the step number. A legend sits above the map and
/// `caption` (e.g. seed, test set, outcome and steps) below it.
///
/// Degenerate input: `scale == 0` or an image over 64 Mi pixels is an
/// `Err`. An empty path draws no line and no markers; positions off the map
/// are drawn at its edge. `view == 0` draws no windows; `every == 0` marks
/// only the first and last step.
pub fn path_figure(
    world: &worldgen::World,
    path: &[IVec2],
    every: usize,
    view: u32,
    scale: u32,
    caption: &str,
) -> Result<Figure> {
    ensure!(scale >= 1, "path_figure: scale must be at least 1");
    let (cw, ch) = map_chart_size(world.width(), world.height(), scale)?;
    let mut items = vec![
        LegendItem::new("path", PATH_COLOR, Swatch::Line(Stroke::Solid)),
        LegendItem::new("start", START_COLOR, Swatch::Circle),
        LegendItem::new("end", END_COLOR, Swatch::Square),
    ];
    if view > 0 {
        let label = if every > 0 {
            format!("{view} x {view} view every {every} steps")
        } else {
            format!("{view} x {view} view")
        };
        items.push(LegendItem::new(
            &label,
            VIEW_COLOR,
            Swatch::Line(Stroke::Dotted),
        ));
    }
    let legend_h = legend_height(&items, cw)?;
    let caption_h = if caption.is_empty() { 0 } else { 30 };
    let h = ch + legend_h + caption_h;
    let mut marked: Vec<usize> = (0..path.len())
        .filter(|&t| t == 0 || (every > 0 && t % every == 0))
        .collect();
    if let Some(last) = path.len().checked_sub(1) {
        if marked.last() != Some(&last) {
            marked.push(last);
        }
    }
    let wh = f64::from(world.height());
    render(cw, h, |root| {
        let area = header(root, "", &items)?;
        let (map_area, cap_area) = area.split_vertically(ch);
        let chart = map_chart(&map_area, world)?;
        let plot = chart.plotting_area();
        let level = |c: worldgen::Cell| match c {
            worldgen::Cell::Background => None,
            worldgen::Cell::Path => Some(MAP_PATH),
            worldgen::Cell::Target => Some(MAP_TARGET),
        };
        draw_cells(plot, world, MAP_BACKGROUND, &level)?;
        let half = i64::from(view / 2);
        let (ww, whi) = (i64::from(world.width()), i64::from(world.height()));
        for &t in &marked {
            if view == 0 {
                break;
            }
            let p = path[t];
            let (l, tp) = (i64::from(p.x) - half, i64::from(p.y) - half);
            let (r, b) = (l + i64::from(view), tp + i64::from(view));
            let cx = |v: i64| v.clamp(0, ww) as f64;
            let cy = |v: i64| wh - v.clamp(0, whi) as f64;
            let square = [
                (cx(l), cy(tp)),
                (cx(r), cy(tp)),
                (cx(r), cy(b)),
                (cx(l), cy(b)),
                (cx(l), cy(tp)),
            ];
            plot.draw(&DashedPathElement::new(
                square,
                3,
                3,
                VIEW_COLOR.stroke_width(2),
            ))?;
        }
        let pts: Vec<Pt> = path.iter().map(|&p| cell_centre(p, world)).collect();
        let style = PATH_COLOR.stroke_width((scale * 3 / 8).clamp(1, 5));
        if pts.len() >= 2 {
            plot.draw(&PathElement::new(pts.clone(), style))?;
        }
        // map_coordinate gives pixels of the whole figure: markers go on `root`
        let r = (scale as i32).clamp(3, 12) / 2 + 2;
        if let (Some(&first), Some(&last)) = (pts.first(), pts.last()) {
            let (ex, ey) = plot.map_coordinate(&last);
            let sq = [(ex - r, ey - r), (ex + r, ey + r)];
            root.draw(&Rectangle::new(sq, END_COLOR.filled()))?;
            root.draw(&Rectangle::new(sq, WHITE.stroke_width(1)))?;
            let c = plot.map_coordinate(&first);
            root.draw(&Circle::new(c, r, START_COLOR.filled()))?;
            root.draw(&Circle::new(c, r, WHITE.stroke_width(1)))?;
        }
        let font = (FONT, LABEL_FONT).into_font().color(&WHITE);
        for &t in &marked {
            let (px, py) = plot.map_coordinate(&pts[t]);
            let style = font.pos(Pos::new(HPos::Left, VPos::Bottom));
            root.draw(&Text::new(t.to_string(), (px + r + 2, py - r - 1), style))?;
        }
        if !caption.is_empty() {
            let (w, _) = cap_area.dim_in_pixel();
            let style = (FONT, LEGEND_FONT)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            cap_area.draw(&Text::new(caption.to_string(), (w as i32 / 2, 4), style))?;
        }
        Ok(())
    })
}

/// Success from every start over the world: each start cell filled with the
/// viridis colour ([`map_color`]) of its rate, other cells light gray
/// (background), gray (path) or black (target); a gray centre marks a start
/// on the path. Cells are `scale` pixels wide, with pixel axes; a colour bar
/// labelled "success rate" stands right of the map, `title` and a legend of
/// the cell colours above it.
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
) -> Result<Figure> {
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
    const BAR_W: u32 = 120;
    let (cw, ch) = map_chart_size(world.width(), world.height(), scale)?;
    let items = [
        LegendItem::new("background", START_MAP_BACKGROUND, Swatch::Square),
        LegendItem::new("path", MAP_PATH, Swatch::Square),
        LegendItem::new("target", START_MAP_TARGET, Swatch::Square),
    ];
    let w = (cw + BAR_W).max(480);
    let head = header_height(title, &items, w)?;
    let h = ch + head;
    let x_off = (w - cw - BAR_W) as i32 / 2;
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        let area = area.margin(0, 0, x_off, 0);
        let (map_area, bar_area) = area.split_horizontally(cw);
        let chart = map_chart(&map_area, world)?;
        let plot = chart.plotting_area();
        let level = |c: worldgen::Cell| match c {
            worldgen::Cell::Background => None,
            worldgen::Cell::Path => Some(MAP_PATH),
            worldgen::Cell::Target => Some(START_MAP_TARGET),
        };
        draw_cells(plot, world, START_MAP_BACKGROUND, &level)?;
        let wh = f64::from(world.height());
        for (&p, &r) in starts.iter().zip(rates) {
            if !r.is_finite() {
                continue;
            }
            let (x, y) = (f64::from(p.x), wh - f64::from(p.y));
            plot.draw(&Rectangle::new(
                [(x, y), (x + 1.0, y - 1.0)],
                map_color(r).filled(),
            ))?;
            if world.get(p) == worldgen::Cell::Path && scale >= 3 {
                let (a, b) = (1.0 / 3.0, 2.0 / 3.0);
                let inner = [(x + a, y - a), (x + b, y - b)];
                plot.draw(&Rectangle::new(inner, RGBColor(128, 128, 128).filled()))?;
            }
        }
        let mut bar = ChartBuilder::on(&bar_area)
            .margin(MARGIN)
            .margin_left(16)
            .x_label_area_size(X_AREA)
            .right_y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?
            .set_secondary_coord(0.0..1.0, 0.0..1.0);
        bar.configure_mesh().disable_mesh().disable_axes().draw()?;
        bar.configure_secondary_axes()
            .label_style((FONT, LABEL_FONT))
            .axis_desc_style((FONT, DESC_FONT))
            .y_desc("success rate")
            .y_label_formatter(&tick_label)
            .draw()?;
        const STEPS: usize = 128;
        for i in 0..STEPS {
            let (a, b) = (i as f64 / STEPS as f64, (i + 1) as f64 / STEPS as f64);
            let c = map_color((a + b) / 2.0);
            bar.plotting_area()
                .draw(&Rectangle::new([(0.0, a), (1.0, b)], c.filled()))?;
        }
        Ok(())
    })
}

/// Fig. 5b, 900 x 560: the four Q-values (or, with `y_label` "logit", an
/// actor-critic's action logits) of `q` (up, down, left, right: the
/// agent's action order) against the step index (0-based) as Okabe-Ito
/// lines, with a small dot on the chosen action's line at each step
/// (`actions[t]`); below, a strip shows at each step the actions' rank
/// order (best on top, as the report's Fig. 5b), the chosen one ringed.
///
/// Degenerate input: no steps, no finite Q-value, more actions than steps, or
/// an action index above 3 is an `Err`. Fewer actions than steps is allowed
/// (e.g. no action at the final state). Non-finite Q-values are skipped
/// (lines break; ranks order only the finite ones). A single step is drawn
/// as dots; all-equal values get a y range of ± 0.5 (or ± 10 %).
pub fn qvalue_figure(
    title: &str,
    y_label: &str,
    q: &[[f32; 4]],
    actions: &[usize],
) -> Result<Figure> {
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
    let (x0, x1) = linear_axis(-0.5, q.len() as f64 - 0.5, 0.0)?;
    let lines: Vec<(Prepared, RGBColor, Stroke)> = (0..4)
        .map(|a| {
            let s = Series {
                points: q
                    .iter()
                    .enumerate()
                    .map(|(t, v)| (t as f64, f64::from(v[a])))
                    .collect(),
                ..Series::default()
            };
            (Prepared::new(&s, &|_| true), line_color(a), Stroke::Solid)
        })
        .collect();
    let marks: Vec<(Pt, RGBColor)> = actions
        .iter()
        .enumerate()
        .map(|(t, &a)| ((t as f64, f64::from(q[t][a])), line_color(a)))
        .filter(|(p, _)| p.1.is_finite())
        .collect();
    let mut items: Vec<LegendItem> = (0..4)
        .map(|a| LegendItem::new(ACTION_NAMES[a], line_color(a), Swatch::Line(Stroke::Solid)))
        .collect();
    items.push(LegendItem::new(
        "chosen action (dot on its line, ring in the rank strip)",
        MUTED,
        Swatch::Circle,
    ));
    let step_fmt = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 && *v >= 0.0 {
            format!("{}", v.round())
        } else {
            String::new()
        }
    };
    let chart = LineChart {
        x_label: "",
        y_label,
        y,
        series: lines,
        marks,
        x_fmt: Some(&step_fmt),
        hide_x_labels: true,
    };
    let (w, h) = QVALUE_SIZE;
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        let (_, ah) = area.dim_in_pixel();
        let (upper, lower) = area.split_vertically(ah.saturating_sub(130));
        draw_line_chart(&upper, x0..x1, &chart)?;
        let mut strip = ChartBuilder::on(&lower)
            .margin(MARGIN)
            .margin_right(3 * MARGIN)
            .x_label_area_size(X_AREA)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(x0..x1, 0.5..4.5)?;
        strip
            .configure_mesh()
            .disable_y_mesh()
            .bold_line_style(GRID_BOLD)
            .light_line_style(GRID_LIGHT)
            .max_light_lines(4)
            .label_style((FONT, LABEL_FONT))
            .axis_desc_style((FONT, DESC_FONT))
            .x_label_formatter(&step_fmt)
            .y_labels(4)
            .y_label_formatter(&|v: &f64| match v.round() as i64 {
                4 => "best".to_string(),
                1 => "worst".to_string(),
                _ => String::new(),
            })
            .x_desc("step")
            .y_desc("rank")
            .draw()?;
        let plot = strip.plotting_area();
        for (t, v) in q.iter().enumerate() {
            let mut order: Vec<usize> = (0..4).filter(|&a| v[a].is_finite()).collect();
            order.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
            for (rank, &a) in order.iter().enumerate() {
                let c = (t as f64, 4.0 - rank as f64);
                plot.draw(&Circle::new(c, 3, line_color(a).filled()))?;
                if actions.get(t) == Some(&a) {
                    plot.draw(&Circle::new(c, 6, BLACK.stroke_width(1)))?;
                }
            }
        }
        Ok(())
    })
}

/// One horizontal bar per configuration (first bar at the top), 900 pixels
/// wide and 40 pixels per bar tall (at least 300), with a black error bar
/// from `lo` to `hi` (legend entry `error_label`, which says what the error
/// bars are; drawn only when some bar has one) and, where `reference` is
/// `Some`, a dark diamond at the report's value (legend entry "report").
/// The value axis, labelled `y_label`, always includes 0; labels are
/// written left of the bars, in a smaller font if long and cut with "…" if
/// still longer than 40 % of the width.
///
/// Degenerate input: no bars or more than 100 is an `Err`. A non-finite
/// `value` draws no bar and "n/a" instead; non-finite `lo` or `hi` draws no
/// error bar (`lo > hi` is swapped); a non-finite reference draws no diamond.
/// All-zero or all-NaN values give a 0..0.5 axis.
pub fn bar_chart(title: &str, y_label: &str, error_label: &str, bars: &[Bar]) -> Result<Figure> {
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
    let bar_color = line_color(0);
    let mut items = vec![LegendItem::new("measured", bar_color, Swatch::Bar)];
    let has_error = |b: &Bar| b.lo.is_finite() && b.hi.is_finite() && b.lo != b.hi;
    if bars.iter().any(has_error) {
        items.push(LegendItem::new(error_label, BLACK, Swatch::ErrorBar));
    }
    if bars.iter().any(|b| b.reference.is_some_and(f64::is_finite)) {
        items.push(LegendItem::new("report", REFERENCE_COLOR, Swatch::Diamond));
    }
    render(w, h, |root| {
        let area = header(root, title, &items)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .margin_right(28)
            .x_label_area_size(X_AREA)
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
                    .color(&MUTED)
                    .pos(Pos::new(HPos::Left, VPos::Center));
                root.draw(&Text::new("n/a", (zx + 6, zy), style))?;
            }
            if has_error(b) {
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

/// Registers DejaVu Sans as "sans-serif" for plotters' text layout once;
/// every later call reports the first call's outcome.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    ensure!(ok, "the bundled DejaVu Sans font could not be loaded");
    Ok(())
}

/// resvg's options, with DejaVu Sans as its only font and as "sans-serif".
fn svg_options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut opt = usvg::Options {
            font_family: "DejaVu Sans".to_string(),
            ..usvg::Options::default()
        };
        let db = opt.fontdb_mut();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        opt
    })
}

/// Checks a `w` x `h` figure is neither empty nor over the size limit.
fn pixel_bytes(w: u32, h: u32) -> Result<usize> {
    ensure!(w > 0 && h > 0, "figure size {w}x{h} is empty");
    let n = u64::from(w) * u64::from(h);
    ensure!(
        n <= MAX_PIXELS,
        "figure size {w}x{h} is over the limit of {MAX_PIXELS} pixels"
    );
    Ok(n as usize * 3)
}

/// Draws on a white `w` x `h` SVG canvas and rasterizes the result.
/// Draws a figure of `w` x `h` pixels once, as SVG on white, and rasterizes
/// that SVG to the PNG (resvg, the embedded DejaVu font).
pub fn render(w: u32, h: u32, draw: impl FnOnce(&Area<'_>) -> Result<()>) -> Result<Figure> {
    pixel_bytes(w, h)?;
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present().context("finishing the figure")?;
    }
    let png = rasterize(&svg, w, h)?;
    Ok(Figure {
        svg,
        png,
        size: (w, h),
    })
}

/// The SVG `svg` of `w` x `h` pixels as an RGB PNG, on white.
fn rasterize(svg: &str, w: u32, h: u32) -> Result<Vec<u8>> {
    let tree = usvg::Tree::from_str(svg, svg_options()).context("reading the figure's SVG")?;
    let mut pixmap = tiny_skia::Pixmap::new(w, h).context("allocating the figure")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    // opaque on white, so the premultiplied RGBA is plain RGB plus 255
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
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
#[derive(Clone)]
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

    /// The series with y values limited to the axis range `lo..hi` (drawn
    /// at its edge), so nothing is drawn over the axes or margins.
    fn limited(&self, (lo, hi): (f64, f64)) -> Prepared {
        let c = |y: f64| y.clamp(lo, hi);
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
    /// Lines (already limited to `y`), their colours and strokes.
    series: Vec<(Prepared, RGBColor, Stroke)>,
    /// Small dots (chosen actions), in their colours.
    marks: Vec<(Pt, RGBColor)>,
    /// x tick labels, instead of [`fmt_tick`].
    x_fmt: Option<&'s dyn Fn(&f64) -> String>,
    /// No x tick labels (a panel above another that has them).
    hide_x_labels: bool,
}

type MapPlot<'a> = DrawingArea<SVGBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws a chart with axes, bands, lines and marks into `area`.
fn draw_line_chart<XS>(area: &Area<'_>, x: XS, spec: &LineChart) -> Result<()>
where
    XS: AsRangedCoord<Value = f64>,
    XS::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(3 * MARGIN)
        .x_label_area_size(if spec.hide_x_labels { 8 } else { X_AREA })
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(x, spec.y.0..spec.y.1)?;
    let hide = |_: &f64| String::new();
    let mut mesh = styled_mesh!(chart);
    mesh.x_desc(spec.x_label).y_desc(spec.y_label);
    if let Some(f) = spec.x_fmt {
        mesh.x_label_formatter(f);
    }
    if spec.hide_x_labels {
        mesh.x_label_formatter(&hide);
    }
    mesh.draw()?;
    let plot = chart.plotting_area();
    for (p, c, _) in &spec.series {
        for band in &p.bands {
            if let [(x, lo, hi)] = band[..] {
                plot.draw(&PathElement::new(
                    [(x, lo), (x, hi)],
                    c.mix(0.5).stroke_width(LINE_WIDTH),
                ))?;
                continue;
            }
            let mut poly: Vec<Pt> = band.iter().map(|&(x, _, hi)| (x, hi)).collect();
            poly.extend(band.iter().rev().map(|&(x, lo, _)| (x, lo)));
            plot.draw(&Polygon::new(poly, c.mix(BAND_ALPHA).filled()))?;
        }
    }
    for (p, c, stroke) in &spec.series {
        let style = c.stroke_width(LINE_WIDTH);
        for run in &p.runs {
            if *stroke == Stroke::Marker {
                for &pt in run {
                    let tri = triangle(9);
                    let shape = EmptyElement::at(pt)
                        + Polygon::new(tri.clone(), c.filled())
                        + PathElement::new(closed(tri), BLACK.stroke_width(1));
                    plot.draw(&shape)?;
                }
                continue;
            }
            if let [pt] = run[..] {
                plot.draw(&Circle::new(pt, 4, c.filled()))?;
                continue;
            }
            match dash(*stroke) {
                None => plot.draw(&PathElement::new(run.clone(), style))?,
                Some((d, g)) => {
                    plot.draw(&DashedPathElement::new(run.iter().copied(), d, g, style))?
                }
            }
        }
    }
    for &(m, c) in &spec.marks {
        if (spec.y.0..=spec.y.1).contains(&m.1) {
            plot.draw(&Circle::new(m, 3, c.filled()))?;
        }
    }
    Ok(())
}

/// Dash and gap lengths (pixels) of a dashed stroke; `None` for solid lines.
fn dash(stroke: Stroke) -> Option<(i32, i32)> {
    match stroke {
        Stroke::Solid | Stroke::Marker => None,
        Stroke::Dashed => Some((10, 6)),
        Stroke::Dotted => Some((2, 4)),
        Stroke::LongDash => Some((20, 5)),
    }
}

// ---------------------------------------------------------------------------
// Legend and title.

#[derive(Clone, Copy, Debug)]
enum Swatch {
    Line(Stroke),
    Band,
    Circle,
    Square,
    Diamond,
    Triangle,
    Bar,
    ErrorBar,
}

struct LegendItem {
    label: String,
    color: RGBColor,
    swatch: Swatch,
}

impl LegendItem {
    fn new(label: &str, color: RGBColor, swatch: Swatch) -> LegendItem {
        LegendItem {
            label: label.to_string(),
            color,
            swatch,
        }
    }
}

/// The legend entries of series `s` at position `i`: its line (or marker)
/// and, when it has a band with a label, the band.
fn legend_items(s: &Series, i: usize, p: &Prepared) -> Vec<LegendItem> {
    let c = line_color(s.color.unwrap_or(i));
    let swatch = match s.stroke {
        Stroke::Marker => Swatch::Triangle,
        st => Swatch::Line(st),
    };
    let mut items = vec![LegendItem::new(&s.label, c, swatch)];
    if let (true, Some(b)) = (p.has_band(), &s.band_label) {
        items.push(LegendItem::new(b, c, Swatch::Band));
    }
    items
}

/// Rows of the legend and each item's width, for a figure `w` wide.
fn legend_rows(items: &[LegendItem], w: u32) -> Result<(Vec<Vec<usize>>, Vec<i32>)> {
    ensure_font()?;
    let font = (FONT, LEGEND_FONT).into_font();
    let mut widths = Vec::with_capacity(items.len());
    for it in items {
        let (tw, _) = font.box_size(&it.label)?;
        widths.push(SWATCH_W + 8 + tw as i32);
    }
    Ok((wrap(&widths, w as i32 - 20), widths))
}

/// Height of the legend alone (with its padding) in a figure `w` wide.
fn legend_height(items: &[LegendItem], w: u32) -> Result<u32> {
    header_height("", items, w)
}

/// Height of the title and legend strip of [`header`] in a figure `w` wide.
fn header_height(title: &str, items: &[LegendItem], w: u32) -> Result<u32> {
    let (rows, _) = legend_rows(items, w)?;
    let title_h = if title.is_empty() { 0 } else { TITLE_H };
    let top = title_h + rows.len() as u32 * LEGEND_ROW;
    Ok(if top > 0 { top + 6 } else { 0 })
}

/// Draws `title` and a legend (centred rows, wrapped to the width) across
/// the top of `area`; returns the area left below them.
fn header<'a>(area: &Area<'a>, title: &str, items: &[LegendItem]) -> Result<Area<'a>> {
    let (w, h) = area.dim_in_pixel();
    let (rows, widths) = legend_rows(items, w)?;
    let top = header_height(title, items, w)?;
    ensure!(
        top <= h / 2,
        "the title and legend ({} rows) leave too little room for the chart",
        rows.len()
    );
    let title_h = if title.is_empty() { 0 } else { TITLE_H };
    let (head, rest) = area.split_vertically(top);
    if !title.is_empty() {
        let style = (FONT, TITLE_FONT)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        head.draw(&Text::new(title.to_string(), (w as i32 / 2, 10), style))?;
    }
    let font = (FONT, LEGEND_FONT).into_font();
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
    area: &Area<'_>,
    swatch: Swatch,
    color: RGBColor,
    (x, yc): (i32, i32),
) -> Result<()> {
    let line = [(x, yc), (x + SWATCH_W, yc)];
    let style = color.stroke_width(LINE_WIDTH);
    match swatch {
        Swatch::Line(stroke) => match dash(stroke) {
            None => area.draw(&PathElement::new(line, style))?,
            Some((d, g)) => area.draw(&DashedPathElement::new(line, d.min(8), g, style))?,
        },
        Swatch::Band => {
            let r = [(x, yc - 7), (x + SWATCH_W, yc + 7)];
            area.draw(&Rectangle::new(r, color.mix(BAND_ALPHA).filled()))?;
        }
        Swatch::Circle => {
            let c = (x + SWATCH_W / 2, yc);
            area.draw(&Circle::new(c, 6, color.filled()))?;
        }
        Swatch::Square => {
            let (cx, r) = (x + SWATCH_W / 2, 6);
            let sq = [(cx - r, yc - r), (cx + r, yc + r)];
            area.draw(&Rectangle::new(sq, color.filled()))?;
            area.draw(&Rectangle::new(sq, MUTED.stroke_width(1)))?;
        }
        Swatch::Diamond => diamond(area, (x + SWATCH_W / 2, yc), 8, color)?,
        Swatch::Triangle => {
            let tri = triangle(8);
            let shape = EmptyElement::at((x + SWATCH_W / 2, yc))
                + Polygon::new(tri.clone(), color.filled())
                + PathElement::new(closed(tri), BLACK.stroke_width(1));
            area.draw(&shape)?;
        }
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

/// The corners of an upward triangle of "radius" `r` around (0, 0), pixels.
fn triangle(r: i32) -> Vec<(i32, i32)> {
    vec![(0, -r), (r * 7 / 8, r / 2), (-r * 7 / 8, r / 2)]
}

/// `pts` with the first point repeated at the end (a closed outline).
fn closed(mut pts: Vec<(i32, i32)>) -> Vec<(i32, i32)> {
    if let Some(&p) = pts.first() {
        pts.push(p);
    }
    pts
}

/// A filled diamond of half-diagonal `r` with a white outline, centred on `c`.
fn diamond(area: &Area<'_>, c: (i32, i32), r: i32, color: RGBColor) -> Result<()> {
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

    fn decode(fig: &Figure) -> image::RgbImage {
        image::load_from_memory(&fig.png)
            .expect("the figure is a valid PNG")
            .to_rgb8()
    }

    /// The figure is a PNG and an SVG of `size`, and the SVG holds `texts`.
    fn check_figure(fig: &Figure, size: (u32, u32), texts: &[&str]) -> image::RgbImage {
        let img = decode(fig);
        assert_eq!(img.dimensions(), size, "PNG size");
        assert_eq!(fig.size, size);
        let head = format!("<svg width=\"{}\" height=\"{}\"", size.0, size.1);
        assert!(fig.svg.starts_with(&head), "{}", &fig.svg[..80]);
        usvg::Tree::from_str(&fig.svg, svg_options()).expect("the SVG parses");
        let found = svg_texts(&fig.svg);
        for t in texts {
            assert!(
                found.iter().any(|f| f == t),
                "SVG lacks text {t:?}: {found:?}"
            );
        }
        img
    }

    /// The contents of the SVG's `<text>` elements, trimmed.
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..t.find("</text>")?];
                Some(body.trim().to_string())
            })
            .collect()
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
            ..Series::default()
        }
    }

    /// 20 seeds' success and steps at 11 checkpoints, as a run has them.
    /// Per checkpoint episode, every seed's value.
    type PerSeed = Vec<(f64, Vec<f64>)>;

    fn seeds_per_checkpoint() -> (PerSeed, PerSeed) {
        let xs = (0..=10).map(|i| f64::from(i) * 100.0);
        let succ = xs
            .clone()
            .map(|x| {
                let v = (0..20)
                    .map(|s| (0.9 * (1.0 - (-x / 200.0).exp()) + 0.01 * f64::from(s % 7)).min(1.0))
                    .collect();
                (x, v)
            })
            .collect();
        let steps = xs
            .map(|x| {
                let v = (0..20)
                    .map(|s| 45.0 + 400.0 * (-x / 150.0).exp() + f64::from(s))
                    .collect();
                (x, v)
            })
            .collect();
        (succ, steps)
    }

    fn curves() -> (Series, Series) {
        let (succ, steps) = seeds_per_checkpoint();
        let (points, band) = bootstrap_mean(&succ, 1);
        let left = Series {
            label: "success on standard".into(),
            points,
            band: Some(band),
            band_label: Some(bootstrap_label(20)),
            ..Series::default()
        };
        let (points, band) = bootstrap_mean(&steps, 1);
        let right = Series {
            label: "steps".into(),
            points,
            band: Some(band),
            color: Some(1),
            ..Series::default()
        };
        (left, right)
    }

    #[test]
    fn okabe_ito_matches_its_published_values() {
        let check = |name: &str, hex: u32| {
            let (_, c) = OKABE_ITO.iter().find(|(n, _)| *n == name).unwrap();
            let want = RGBColor((hex >> 16) as u8, (hex >> 8) as u8, hex as u8);
            assert_eq!(*c, want, "{name}");
        };
        check("black", 0x000000);
        check("orange", 0xE69F00);
        check("sky blue", 0x56B4E9);
        check("bluish green", 0x009E73);
        check("yellow", 0xF0E442);
        check("blue", 0x0072B2);
        check("vermillion", 0xD55E00);
        check("reddish purple", 0xCC79A7);
        // the first lines are blue, orange, bluish green; colours cycle
        assert_eq!(line_color(0), OKABE_ITO[5].1);
        assert_eq!(line_color(1), OKABE_ITO[1].1);
        assert_eq!(line_color(2), OKABE_ITO[3].1);
        assert_eq!(line_color(8), line_color(0));
    }

    #[test]
    fn map_colour_is_matplotlib_viridis() {
        // matplotlib's viridis: #440154 at 0, #21918c at 0.5, #fde725 at 1
        let check = |rate: f64, hex: u32, tol: i32| {
            let c = map_color(rate);
            let want = [(hex >> 16) as u8, (hex >> 8) as u8, hex as u8];
            let got = image::Rgb([c.0, c.1, c.2]);
            let w = RGBColor(want[0], want[1], want[2]);
            assert!(near(&got, w, tol), "{rate}: {c:?} vs {hex:06x}");
        };
        check(0.0, 0x440154, 0);
        check(0.5, 0x21918c, 2);
        check(1.0, 0xfde725, 0);
        check(-3.0, 0x440154, 0);
        check(7.0, 0xfde725, 0);
        check(f64::NAN, 0x440154, 0);
    }

    #[test]
    fn bootstrap_band_contains_the_mean_and_is_deterministic() {
        let (succ, _) = seeds_per_checkpoint();
        let (line, band) = bootstrap_mean(&succ, 9);
        assert_eq!(line.len(), succ.len());
        for ((x, m), (bx, lo, hi)) in line.iter().zip(&band) {
            assert_eq!(x, bx);
            assert!(lo <= m && m <= hi, "{x}: {lo} {m} {hi}");
        }
        // a spread-out checkpoint has a band of some width, narrower than the data
        let (_, lo, hi) = band[5];
        let (dmin, dmax) = extent(succ[5].1.iter().copied()).unwrap();
        assert!(hi - lo > 0.0 && hi - lo < dmax - dmin);
        assert_eq!(bootstrap_mean(&succ, 9), (line, band));
        // NaN seeds are left out; a checkpoint with none is skipped
        let (line, _) = bootstrap_mean(&[(0.0, vec![f64::NAN]), (1.0, vec![0.5, f64::NAN])], 1);
        assert_eq!(line, vec![(1.0, 0.5)]);
        assert_eq!(
            bootstrap_label(1),
            "95% bootstrap CI of the mean over 1 seed"
        );
    }

    #[test]
    fn learning_curve_has_two_panels_bands_and_labelled_legend() {
        let (left, right) = curves();
        let fig = learning_curve("best agent", "episode", &left, Some(&right)).unwrap();
        let img = check_figure(
            &fig,
            CURVE_SIZE,
            &[
                "best agent",
                "success on standard",
                "95% bootstrap CI of the mean over 20 seeds",
                "success",
                "steps",
                "episode",
            ],
        );
        assert!(count(&img, line_color(0), 20) > 300, "success line missing");
        assert!(count(&img, line_color(1), 20) > 300, "steps line missing");
        // success is in the upper half, steps in the lower half
        let rows_with = |c: RGBColor| -> Vec<u32> {
            (0..img.height())
                .filter(|&y| y > 100)
                .filter(|&y| (100..img.width()).any(|x| near(img.get_pixel(x, y), c, 10)))
                .collect()
        };
        let s = rows_with(line_color(0));
        let t = rows_with(line_color(1));
        assert!(*s.iter().max().unwrap() < 400 && *t.iter().min().unwrap() > 60);
        assert!(
            t.iter().filter(|&&y| y > 400).count() > 50,
            "steps panel below"
        );
        // without steps: one panel of the chart size
        let one = learning_curve("", "episode", &left, None).unwrap();
        check_figure(&one, CHART_SIZE, &["episode"]);
    }

    #[test]
    fn learning_curve_degenerate_inputs() {
        let empty = series("e", vec![]);
        assert!(learning_curve("t", "episode", &empty, None).is_err());
        let nan = series("n", vec![(0.0, f64::NAN), (1.0, f64::NAN)]);
        assert!(learning_curve("t", "episode", &nan, None).is_err());
        let one = series("one", vec![(5.0, 0.5)]);
        assert!(learning_curve("t", "episode", &one, Some(&empty)).is_err());
        let img = decode(&learning_curve("t", "episode", &one, Some(&one)).unwrap());
        assert!(
            count(&img, line_color(0), 10) > 10,
            "a single point is a dot"
        );
        let wild = series(
            "wild",
            vec![
                (f64::NAN, 1.0),
                (f64::INFINITY, 0.5),
                (1.0, -1e300),
                (2.0, 1e300),
            ],
        );
        learning_curve("t", "episode", &wild, Some(&wild)).unwrap();
        let huge = series("huge", vec![(-f64::MAX, 0.5), (f64::MAX, 0.5)]);
        assert!(learning_curve("t", "episode", &huge, None).is_err());
    }

    #[test]
    fn figures_are_the_same_bytes_twice() {
        let (left, right) = curves();
        let a = learning_curve("t", "episode", &left, Some(&right)).unwrap();
        let b = learning_curve("t", "episode", &left, Some(&right)).unwrap();
        assert_eq!(a.svg, b.svg);
        assert_eq!(a.png, b.png);
        let world = line_world();
        let path: Vec<IVec2> = (3..=10).map(|x| IVec2::new(x, 6)).collect();
        let a = path_figure(&world, &path, 3, 5, 8, "c").unwrap();
        let b = path_figure(&world, &path, 3, 5, 8, "c").unwrap();
        assert_eq!(a.png, b.png);
        assert_eq!(a.svg, b.svg);
    }

    #[test]
    fn png_text_is_resvg_s_regression_su_ccess() {
        // plotters' bitmap text drops each glyph's left side bearing, which
        // spaced letters unevenly ("su ccess"); the PNG is now the SVG
        // rasterized by resvg, which shapes and kerns the text itself
        let fig = render(300, 60, |root| {
            let style = (FONT, 40).into_font().color(&BLACK);
            root.draw(&Text::new("success", (10, 10), style))?;
            Ok(())
        })
        .unwrap();
        assert_eq!(fig.png, rasterize(&fig.svg, 300, 60).unwrap());
        assert_eq!(svg_texts(&fig.svg), ["success"]);
        let img = decode(&fig);
        let inked = (0..img.width())
            .filter(|&x| (0..img.height()).any(|y| img.get_pixel(x, y)[0] < 128))
            .count();
        assert!(inked > 60, "the word is drawn ({inked} inked columns)");
    }

    #[test]
    fn multi_line_draws_strokes_markers_and_grows_with_its_legend() {
        let xs = [1.0, 3.0, 10.0, 30.0, 100.0, 1000.0];
        let train = Series {
            stroke: Stroke::Dashed,
            ..series("train", xs.iter().map(|&x| (x, 0.95)).collect())
        };
        let mut held = series(
            "held-out",
            xs.iter().map(|&x| (x, 0.2 + 0.1 * x.log10())).collect(),
        );
        held.band = Some(xs.iter().map(|&x| (x, 0.0, 0.6 + 0.1 * x)).collect());
        held.band_label = Some("95% band".into());
        held.points.push((0.0, 0.3)); // skipped on a log axis
        let fresh = Series {
            stroke: Stroke::Marker,
            color: Some(3),
            ..series("fresh", vec![(1000.0, 0.5)])
        };
        let oracle = Series {
            stroke: Stroke::Dotted,
            color: Some(4),
            ..series("oracle", vec![(1.0, 1.0), (1000.0, 1.0)])
        };
        let all = [train, held, fresh, oracle];
        let fig = multi_line("g", "worlds", "success", &all, true, Some((0.0, 1.04))).unwrap();
        assert_eq!(
            fig.size, CHART_SIZE,
            "a short legend keeps the standard size"
        );
        let img = check_figure(
            &fig,
            CHART_SIZE,
            &["train", "held-out", "95% band", "fresh", "oracle"],
        );
        assert!(count(&img, line_color(0), 20) > 150, "dashed line");
        assert!(count(&img, line_color(1), 20) > 300, "solid line");
        assert!(count(&img, line_color(3), 20) > 40, "marker");
        assert!(count(&img, line_color(4), 20) > 60, "dotted line");
        let many: Vec<Series> = (0..12)
            .map(|i| {
                series(
                    &format!("configuration number {i}"),
                    vec![(0.0, 0.0), (1.0, 1.0)],
                )
            })
            .collect();
        let big = multi_line("t", "x", "y", &many, false, None).unwrap();
        assert!(big.size.1 > CHART_SIZE.1, "{:?}", big.size);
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
        let bad = |r| multi_line("t", "x", "y", std::slice::from_ref(&one), false, Some(r));
        assert!(bad((1.0, 1.0)).is_err());
        assert!(bad((0.0, f64::NAN)).is_err());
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

    /// The pixel of cell `p`'s point `(dx, dy)` (in cells) in a map figure of
    /// `world` whose map starts `top` pixels down.
    fn map_pixel(
        img: &image::RgbImage,
        top: u32,
        scale: u32,
        p: IVec2,
        d: (f64, f64),
    ) -> image::Rgb<u8> {
        let x0 = MARGIN + Y_AREA - 20;
        let s = f64::from(scale);
        let x = f64::from(x0) + (f64::from(p.x) + d.0) * s;
        let y = f64::from(top + MARGIN) + (f64::from(p.y) + d.1) * s;
        *img.get_pixel(x as u32, y as u32)
    }

    #[test]
    fn path_figure_shows_map_path_markers_views_and_caption() {
        let world = line_world();
        let scale = 10;
        let path: Vec<IVec2> = (3..=12).map(|x| IVec2::new(x, 6)).collect();
        let fig = path_figure(&world, &path, 5, 5, scale, "seed 3, success after 9 steps").unwrap();
        let (cw, ch) = map_chart_size(20, 12, scale).unwrap();
        let img = decode(&fig);
        assert_eq!(img.width(), cw);
        assert!(img.height() > ch);
        check_figure(
            &fig,
            img.dimensions(),
            &[
                "path",
                "start",
                "end",
                "5 x 5 view every 5 steps",
                "0",
                "5",
                "9",
                "seed 3, success after 9 steps",
                "x (pixels)",
            ],
        );
        let top = legend_height(
            &[
                LegendItem::new("path", PATH_COLOR, Swatch::Circle),
                LegendItem::new("start", PATH_COLOR, Swatch::Circle),
                LegendItem::new("end", PATH_COLOR, Swatch::Circle),
                LegendItem::new("5 x 5 view every 5 steps", PATH_COLOR, Swatch::Circle),
            ],
            cw,
        )
        .unwrap();
        let at = |p: IVec2, d| map_pixel(&img, top, scale, p, d);
        assert!(
            near(&at(IVec2::new(17, 6), (0.5, 0.5)), MAP_TARGET, 0),
            "white target"
        );
        assert!(
            near(&at(IVec2::new(15, 6), (0.5, 0.5)), MAP_PATH, 0),
            "gray path"
        );
        assert!(
            near(&at(IVec2::new(1, 1), (0.5, 0.5)), MAP_BACKGROUND, 0),
            "black background"
        );
        assert!(
            near(&at(path[0], (0.5, 0.5)), START_COLOR, 10),
            "start circle"
        );
        assert!(near(&at(path[9], (0.5, 0.5)), END_COLOR, 10), "end square");
        assert!(near(&at(path[7], (0.5, 0.5)), PATH_COLOR, 30), "path line");
        assert!(count(&img, VIEW_COLOR, 30) > 100, "view outlines");
    }

    #[test]
    fn path_figure_degenerate_inputs() {
        let world = line_world();
        assert!(path_figure(&world, &[], 0, 5, 0, "").is_err());
        assert!(path_figure(&world, &[], 0, 5, 1 << 20, "").is_err());
        path_figure(&world, &[], 0, 0, 1, "").unwrap();
        let off: Vec<IVec2> = (-1..=3).rev().map(|x| IVec2::new(x, 6)).collect();
        path_figure(&world, &off, 2, 7, 6, "off the map").unwrap();
        let far = [
            IVec2::new(19, 11),
            IVec2::new(i32::MAX, i32::MIN),
            IVec2::new(-1, 12),
        ];
        path_figure(&world, &far, 1, 4, 3, "").unwrap();
        path_figure(&world, &far, 0, u32::MAX, 3, "").unwrap();
        path_figure(&world, &[IVec2::new(3, 6)], 1, 5, 4, "").unwrap();
    }

    #[test]
    fn start_map_colours_each_start_by_its_rate_with_axes_and_colour_bar() {
        let world = line_world();
        let scale = 10;
        let starts = [IVec2::new(3, 6), IVec2::new(5, 4), IVec2::new(9, 8)];
        let fig = start_map_figure(&world, &starts, &[1.0, 0.0, f64::NAN], "t", scale).unwrap();
        let img = decode(&fig);
        check_figure(
            &fig,
            img.dimensions(),
            &["t", "success rate", "x (pixels)", "y (pixels)", "target"],
        );
        let (cw, ch) = map_chart_size(20, 12, scale).unwrap();
        let w = img.width();
        assert_eq!(w, (cw + 120).max(480));
        let items = [
            LegendItem::new("background", START_MAP_BACKGROUND, Swatch::Square),
            LegendItem::new("path", MAP_PATH, Swatch::Square),
            LegendItem::new("target", START_MAP_TARGET, Swatch::Square),
        ];
        let top = header_height("t", &items, w).unwrap();
        assert_eq!(img.height(), ch + top);
        let x_off = (w - cw - 120) / 2;
        let at = |p: IVec2, d: (f64, f64)| {
            let d = (d.0 + f64::from(x_off) / f64::from(scale), d.1);
            map_pixel(&img, top, scale, p, d)
        };
        // a path start: viridis border, gray centre; an off-path start: viridis all over
        assert!(near(&at(starts[0], (0.1, 0.1)), map_color(1.0), 0));
        assert!(near(&at(starts[0], (0.5, 0.5)), RGBColor(128, 128, 128), 0));
        assert!(near(&at(starts[1], (0.1, 0.1)), map_color(0.0), 0));
        assert!(near(&at(starts[1], (0.5, 0.5)), map_color(0.0), 0));
        // no rate: the cell stays background
        assert!(near(&at(starts[2], (0.5, 0.5)), START_MAP_BACKGROUND, 0));
        assert!(near(
            &at(IVec2::new(17, 6), (0.5, 0.5)),
            START_MAP_TARGET,
            0
        ));
        assert!(near(&at(IVec2::new(12, 6), (0.5, 0.5)), MAP_PATH, 0));
        // the colour bar shows the scale's ends
        assert!(count(&img, map_color(0.02), 3) > 50 && count(&img, map_color(0.98), 3) > 50);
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
    fn qvalue_figure_draws_four_lines_small_chosen_dots_and_rank_strip() {
        let q: Vec<[f32; 4]> = (0..30)
            .map(|t| {
                let b = t as f32 / 30.0;
                [b, b * 0.8, b * 0.5 - 0.1, b * 0.9 + 0.02]
            })
            .collect();
        let actions: Vec<usize> = (0..30).map(|t| if t % 7 == 3 { 2 } else { 0 }).collect();
        let fig = qvalue_figure("Q", "Q-value", &q, &actions).unwrap();
        let img = check_figure(
            &fig,
            QVALUE_SIZE,
            &[
                "up", "down", "left", "right", "step", "rank", "best", "worst",
            ],
        );
        for a in 0..4 {
            assert!(count(&img, line_color(a), 20) > 100, "action line {a}");
        }
        // small dots: no ring of black around them in the top panel
        assert!(fig.svg.matches("<circle").count() >= 30 + 4 * 30);
    }

    #[test]
    fn qvalue_figure_degenerate_inputs() {
        assert!(qvalue_figure("", "Q-value", &[], &[]).is_err());
        assert!(qvalue_figure("", "Q-value", &[[0.0; 4]], &[0, 1]).is_err());
        assert!(qvalue_figure("", "Q-value", &[[0.0; 4]], &[4]).is_err());
        assert!(qvalue_figure("", "Q-value", &[[f32::NAN; 4]], &[0]).is_err());
        qvalue_figure("", "Q-value", &[[0.5; 4]], &[1]).unwrap();
        qvalue_figure(
            "",
            "Q-value",
            &[[1.0, f32::NAN, 0.0, f32::INFINITY], [0.0; 4]],
            &[1],
        )
        .unwrap();
        qvalue_figure("", "Q-value", &[[f32::MAX, f32::MIN, 0.0, 1.0]; 3], &[]).unwrap();
    }

    #[test]
    fn bar_chart_says_what_its_error_bars_are_and_draws_references() {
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
        let fig = bar_chart("Table I", "success", "± std over 20 seeds", &bars).unwrap();
        let img = check_figure(
            &fig,
            (900, 300),
            &["Table I", "measured", "± std over 20 seeds", "report"],
        );
        assert!(count(&img, line_color(0), 0) > 4 * 500, "bars");
        assert!(
            count(&img, REFERENCE_COLOR, 0) > 4 * 60,
            "reference diamonds"
        );
        assert!(!svg_texts(&fig.svg).contains(&"interval".to_string()));
        // no error bars and no references: neither legend entry
        let plain: Vec<Bar> = bars
            .iter()
            .map(|b| Bar {
                lo: b.value,
                hi: b.value,
                reference: None,
                ..b.clone()
            })
            .collect();
        let fig = bar_chart("t", "y", "± std", &plain).unwrap();
        let texts = svg_texts(&fig.svg);
        assert!(
            !texts.iter().any(|t| t == "± std" || t == "report"),
            "{texts:?}"
        );
    }

    #[test]
    fn bar_chart_degenerate_inputs() {
        assert!(bar_chart("t", "y", "e", &[]).is_err());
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
            "e",
            &[bar(f64::NAN, f64::NAN, f64::NAN, Some(f64::NAN))],
        )
        .unwrap();
        bar_chart("t", "y", "e", &[bar(0.0, 0.0, 0.0, None)]).unwrap();
        bar_chart(
            "t",
            "y",
            "e",
            &[bar(-2.0, 1.0, -3.0, Some(5.0)), bar(1.0, 0.5, 1.5, None)],
        )
        .unwrap();
        let many: Vec<Bar> = (0..101).map(|_| bar(1.0, 1.0, 1.0, None)).collect();
        assert!(bar_chart("t", "y", "e", &many).is_err());
    }

    #[test]
    fn save_writes_the_png_and_the_svg_beside_it() {
        let dir = std::env::temp_dir().join(format!("plots-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = multi_line(
            "t",
            "x",
            "y",
            &[series("a", vec![(0.0, 1.0), (1.0, 2.0)])],
            false,
            None,
        )
        .unwrap();
        fig.save(&dir.join("f.png")).unwrap();
        assert_eq!(std::fs::read(dir.join("f.png")).unwrap(), fig.png);
        assert_eq!(std::fs::read_to_string(dir.join("f.svg")).unwrap(), fig.svg);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
