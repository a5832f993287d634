//! The figure of `bench-suite explain` ([`figure`]): relevance maps beside
//! the agent's view along an episode.
//!
//! Left, the world (background black, path gray, target white) with the
//! episode's path (orange), its start (bluish green circle) and the view
//! window of each drawn step (dotted sky blue). Right, one column per drawn
//! step (up to [`COLUMNS`] a row, wrapping): the step and action; the 7 x 7
//! view as the agent sees it (gray levels, its own cell ringed); the
//! relevance of every view pixel for the Q-value of the action taken; the
//! relevance of the memory features (the history's rows of 4, up, down,
//! left, right, most recent on top; then the visit trace as a view-sized
//! map); and the four Q-values, the action taken filled orange (with
//! `--contrast`, the action it is weighed against light blue). Relevance uses one
//! diverging scale (ColorBrewer's RdBu from the `colorous` crate: red
//! positive, near-white 0, blue negative) shared by every drawn map, shown by the
//! colour bar on the right. Drawn once as SVG, rasterized to PNG
//! ([`crate::plots::render`]).

use crate::explain::Explanation;
use crate::plots::{render, Area, Figure, OKABE_ITO};
use anyhow::{ensure, Result};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Most step columns in a row of the figure.
pub const COLUMNS: usize = 8;

const FONT: &str = "sans-serif";
/// Side of a view or relevance cell, in pixels.
const CELL: i32 = 14;
/// Width of a step's column, in pixels: each drawn step widens the figure
/// by this much, up to [`COLUMNS`] steps.
pub const COLUMN_WIDTH: u32 = 140;
const COL_W: i32 = COLUMN_WIDTH as i32;
/// Width of the row labels left of the columns.
const LABEL_W: i32 = 92;
/// Scale of the world map: pixels a cell.
const WORLD_SCALE: i32 = 4;
/// Width of the colour bar's area.
const BAR_AREA: i32 = 110;
const TITLE_H: i32 = 64;
const MARGIN: i32 = 16;
/// Width of a Q-value cell.
const Q_W: i32 = 32;
const Q_H: i32 = 24;
const GAP: i32 = 10;

const PATH_COLOR: RGBColor = OKABE_ITO[1].1;
const VIEW_COLOR: RGBColor = OKABE_ITO[2].1;
const START_COLOR: RGBColor = OKABE_ITO[3].1;
const TAKEN_COLOR: RGBColor = RGBColor(253, 219, 160);
const VERSUS_COLOR: RGBColor = RGBColor(204, 226, 242);
const FRAME: RGBColor = RGBColor(120, 120, 120);

/// The diverging colour of `v` on the scale `[-scale, scale]` (clamped):
/// RdBu, red for positive, a near-white light gray for 0, blue for
/// negative.
pub fn relevance_color(v: f64, scale: f64) -> RGBColor {
    let t = if scale > 0.0 && v.is_finite() {
        (0.5 - 0.5 * v / scale).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let c = colorous::RED_BLUE.eval_continuous(t);
    RGBColor(c.r, c.g, c.b)
}

/// The layout of one step's column, as offsets from its top.
struct Block {
    view_y: i32,
    rel_y: i32,
    hist_y: i32,
    hist_rows: i32,
    trace_y: Option<i32>,
    q_y: i32,
    height: i32,
}

impl Block {
    fn of(e: &Explanation) -> Block {
        let map = e.view as i32 * CELL;
        let view_y = 22;
        let rel_y = view_y + map + GAP;
        let hist_y = rel_y + map + GAP;
        let hist_rows = (e.history_features as i32 + 3) / 4;
        let mut y = hist_y + hist_rows * CELL + if hist_rows > 0 { GAP } else { 0 };
        let trace_y = (e.trace_features > 0).then(|| {
            let t = y;
            y += map + GAP;
            t
        });
        let q_y = y;
        Block {
            view_y,
            rel_y,
            hist_y,
            hist_rows,
            trace_y,
            q_y,
            height: q_y + Q_H + 2 * GAP,
        }
    }
}

/// Draws steps `first .. first + steps` of `e` (fewer if the episode is
/// shorter) on `world`. Errors: no step to draw (the episode is shorter
/// than `first + 1` steps), or a figure over the size limit.
pub fn figure(e: &Explanation, world: &worldgen::World, first: u32, steps: u32) -> Result<Figure> {
    let n = e.steps.len();
    let first = first as usize;
    ensure!(
        first < n,
        "--first {first}: the episode has steps 0..{n} only"
    );
    let drawn = &e.steps[first..(first + steps as usize).min(n)];
    let scale = drawn
        .iter()
        .flat_map(|s| s.relevance.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let block = Block::of(e);
    let cols = drawn.len().min(COLUMNS) as i32;
    let rows = drawn.len().div_ceil(COLUMNS) as i32;
    let world_w = world.width() as i32 * WORLD_SCALE;
    let world_h = world.height() as i32 * WORLD_SCALE;
    let grid_x = MARGIN + world_w + 2 * MARGIN;
    let w = grid_x + LABEL_W + cols * COL_W + BAR_AREA;
    let h = TITLE_H + (rows * block.height).max(world_h + 90) + MARGIN;
    render(w as u32, h as u32, |root| {
        title(root, e, first, drawn.len(), w)?;
        world_panel(root, e, world, first, drawn.len())?;
        for (k, s) in drawn.iter().enumerate() {
            let (r, c) = ((k / COLUMNS) as i32, (k % COLUMNS) as i32);
            let x = grid_x + LABEL_W + c * COL_W;
            let y = TITLE_H + r * block.height;
            if c == 0 {
                row_labels(root, e, &block, grid_x, y)?;
            }
            step_column(root, e, &block, s, scale, x, y)?;
        }
        colour_bar(root, scale, w - BAR_AREA + 20, TITLE_H + 22)?;
        Ok(())
    })
}

fn text(root: &Area<'_>, s: &str, (x, y): (i32, i32), size: u32, h: HPos, v: VPos) -> Result<()> {
    let style = (FONT, size).into_font().color(&BLACK).pos(Pos::new(h, v));
    root.draw(&Text::new(s.to_string(), (x, y), style))?;
    Ok(())
}

fn title(root: &Area<'_>, e: &Explanation, first: usize, drawn: usize, w: i32) -> Result<()> {
    let method = match e.lrp_epsilon {
        Some(eps) => format!("{}, epsilon {eps}", e.method),
        None => e.method.clone(),
    };
    let what = if e.contrast {
        "Q(s, a) - Q(s, b), a the action taken, b the best other"
    } else {
        "Q(s, a) of the action taken"
    };
    let line1 = format!("{}: relevance ({method}) of each input for {what}", e.agent);
    let play = if e.eval_epsilon > 0.0 {
        format!("epsilon-greedy {}", e.eval_epsilon)
    } else {
        "greedy".to_string()
    };
    let line2 = format!(
        "seed {}, episode {}; {}; start ({}, {}); {play}; {} after {} steps; steps {}..{} drawn",
        e.seed,
        e.episode,
        e.world,
        e.start[0],
        e.start[1],
        e.outcome,
        e.steps.len(),
        first,
        first + drawn - 1
    );
    text(root, &line1, (w / 2, 10), 20, HPos::Center, VPos::Top)?;
    text(root, &line2, (w / 2, 38), 15, HPos::Center, VPos::Top)?;
    Ok(())
}

/// The world with the path, the start and the drawn steps' view windows.
fn world_panel(
    root: &Area<'_>,
    e: &Explanation,
    world: &worldgen::World,
    first: usize,
    drawn: usize,
) -> Result<()> {
    let (x0, y0) = (MARGIN, TITLE_H + 22);
    let s = WORLD_SCALE;
    let (ww, wh) = (world.width() as i32, world.height() as i32);
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + ww * s, y0 + wh * s)],
        BLACK.filled(),
    ))?;
    for (y, row) in world.cells().chunks(world.width() as usize).enumerate() {
        let mut x = 0;
        while x < row.len() {
            let mut end = x + 1;
            while end < row.len() && row[end] == row[x] {
                end += 1;
            }
            let c = match row[x] {
                worldgen::Cell::Background => None,
                worldgen::Cell::Path => Some(RGBColor(150, 150, 150)),
                worldgen::Cell::Target => Some(WHITE),
            };
            if let Some(c) = c {
                let (px, py) = (x0 + x as i32 * s, y0 + y as i32 * s);
                let r = [(px, py), (x0 + end as i32 * s, py + s)];
                root.draw(&Rectangle::new(r, c.filled()))?;
            }
            x = end;
        }
    }
    let centre = |p: [i32; 2]| {
        (
            x0 + p[0].clamp(0, ww - 1) * s + s / 2,
            y0 + p[1].clamp(0, wh - 1) * s + s / 2,
        )
    };
    let half = e.view as i32 / 2;
    for st in &e.steps[first..first + drawn] {
        let (l, t) = (st.position[0] - half, st.position[1] - half);
        let (r, b) = (l + e.view as i32, t + e.view as i32);
        let cx = |v: i32| x0 + v.clamp(0, ww) * s;
        let cy = |v: i32| y0 + v.clamp(0, wh) * s;
        let square = [
            (cx(l), cy(t)),
            (cx(r), cy(t)),
            (cx(r), cy(b)),
            (cx(l), cy(b)),
            (cx(l), cy(t)),
        ];
        root.draw(&DashedPathElement::new(
            square,
            2,
            3,
            VIEW_COLOR.stroke_width(1),
        ))?;
    }
    let mut pts: Vec<(i32, i32)> = e.steps.iter().map(|st| centre(st.position)).collect();
    pts.push(centre(e.end));
    if pts.len() >= 2 {
        root.draw(&PathElement::new(pts.clone(), PATH_COLOR.stroke_width(2)))?;
    }
    let c = centre(e.start);
    root.draw(&Circle::new(c, 5, START_COLOR.filled()))?;
    root.draw(&Circle::new(c, 5, WHITE.stroke_width(1)))?;
    let below = y0 + wh * s + 8;
    let lines = [
        format!("path: {} steps, {}", e.steps.len(), e.outcome),
        "circle: start; dotted: the drawn steps' views".to_string(),
    ];
    for (i, l) in lines.iter().enumerate() {
        text(
            root,
            l,
            (x0, below + 20 * i as i32),
            14,
            HPos::Left,
            VPos::Top,
        )?;
    }
    Ok(())
}

fn row_labels(root: &Area<'_>, e: &Explanation, b: &Block, x: i32, y: i32) -> Result<()> {
    let map = e.view as i32 * CELL;
    let mut labels = vec![
        (y + b.view_y + map / 2, "view".to_string()),
        (y + b.rel_y + map / 2, "relevance".to_string()),
    ];
    if b.hist_rows > 0 {
        labels.push((y + b.hist_y + b.hist_rows * CELL / 2, "history".to_string()));
    }
    if let Some(t) = b.trace_y {
        labels.push((y + t + map / 2, "visit trace".to_string()));
    }
    labels.push((y + b.q_y + Q_H / 2, "Q(s, .)".to_string()));
    for (ly, l) in labels {
        text(
            root,
            &l,
            (x + LABEL_W - 8, ly),
            15,
            HPos::Right,
            VPos::Center,
        )?;
    }
    if b.hist_rows > 0 {
        // the history's layout: columns are actions, rows go back in time
        let ly = y + b.hist_y + b.hist_rows * CELL / 2 + 16;
        for (i, l) in ["cols U D L R,", "newest on top"].iter().enumerate() {
            let at = (x + LABEL_W - 8, ly + 13 * i as i32);
            text(root, l, at, 11, HPos::Right, VPos::Center)?;
        }
    }
    Ok(())
}

/// A `side` x `side` map of `values` at (x, y), coloured by `color`.
fn cells(
    root: &Area<'_>,
    values: &[f64],
    cols: usize,
    (x, y): (i32, i32),
    color: &dyn Fn(f64) -> RGBColor,
) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        let (cx, cy) = (x + (i % cols) as i32 * CELL, y + (i / cols) as i32 * CELL);
        root.draw(&Rectangle::new(
            [(cx, cy), (cx + CELL, cy + CELL)],
            color(v).filled(),
        ))?;
    }
    let rows = values.len().div_ceil(cols) as i32;
    root.draw(&Rectangle::new(
        [(x, y), (x + cols as i32 * CELL, y + rows * CELL)],
        FRAME.stroke_width(1),
    ))?;
    Ok(())
}

/// Rings the centre cell (the agent) of a view-sized map at (x, y).
fn ring_centre(root: &Area<'_>, view: u32, (x, y): (i32, i32)) -> Result<()> {
    let c = (view / 2) as i32 * CELL;
    root.draw(&Rectangle::new(
        [(x + c, y + c), (x + c + CELL, y + c + CELL)],
        PATH_COLOR.stroke_width(2),
    ))?;
    Ok(())
}

fn step_column(
    root: &Area<'_>,
    e: &Explanation,
    b: &Block,
    s: &crate::explain::ExplainedStep,
    scale: f64,
    x: i32,
    y: i32,
) -> Result<()> {
    let view_len = (e.view * e.view) as usize;
    let map = e.view as i32 * CELL;
    let mx = x + (COL_W - map) / 2 - 8;
    let mut label = format!("t = {}: {}", s.t, s.action);
    if let Some(b) = &s.versus {
        label += &format!(" vs {b}");
    }
    if !s.greedy {
        label += " (explored)";
    }
    text(
        root,
        &label,
        (mx + map / 2, y + 2),
        15,
        HPos::Center,
        VPos::Top,
    )?;
    let view: Vec<f64> = s.input[..view_len].iter().map(|&v| f64::from(v)).collect();
    let gray = |v: f64| {
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        RGBColor(g, g, g)
    };
    cells(root, &view, e.view as usize, (mx, y + b.view_y), &gray)?;
    ring_centre(root, e.view, (mx, y + b.view_y))?;
    let color = |v: f64| relevance_color(v, scale);
    cells(
        root,
        &s.relevance[..view_len],
        e.view as usize,
        (mx, y + b.rel_y),
        &color,
    )?;
    ring_centre(root, e.view, (mx, y + b.rel_y))?;
    let hist = &s.relevance[view_len..view_len + e.history_features];
    if !hist.is_empty() {
        let hx = mx + (map - 4 * CELL) / 2;
        cells(root, hist, 4, (hx, y + b.hist_y), &color)?;
    }
    if let Some(t) = b.trace_y {
        let trace = &s.relevance[view_len + e.history_features..];
        cells(root, trace, e.view as usize, (mx, y + t), &color)?;
        ring_centre(root, e.view, (mx, y + t))?;
    }
    let qx = x + (COL_W - 4 * Q_W) / 2 - 8;
    let qy = y + b.q_y;
    for (a, (name, q)) in ["U", "D", "L", "R"].iter().zip(s.q).enumerate() {
        let cx = qx + a as i32 * Q_W;
        let name_a = crate::explain::action_name(worldgen::task::Action::from_index(a));
        let fill = if name_a == s.action {
            TAKEN_COLOR
        } else if s.versus.as_deref() == Some(name_a) {
            VERSUS_COLOR
        } else {
            WHITE
        };
        root.draw(&Rectangle::new(
            [(cx, qy), (cx + Q_W, qy + Q_H)],
            fill.filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(cx, qy), (cx + Q_W, qy + Q_H)],
            FRAME.stroke_width(1),
        ))?;
        text(
            root,
            &format!("{q:.2}"),
            (cx + Q_W / 2, qy + Q_H / 2),
            11,
            HPos::Center,
            VPos::Center,
        )?;
        text(
            root,
            name,
            (cx + Q_W / 2, qy + Q_H + 2),
            11,
            HPos::Center,
            VPos::Top,
        )?;
    }
    Ok(())
}

/// The vertical colour bar of `[-scale, scale]` at (x, y), with its ticks.
fn colour_bar(root: &Area<'_>, scale: f64, x: i32, y: i32) -> Result<()> {
    const H: i32 = 240;
    const W: i32 = 18;
    const STEPS: i32 = 120;
    for i in 0..STEPS {
        let (a, b) = (y + i * H / STEPS, y + (i + 1) * H / STEPS);
        let v = scale * (1.0 - 2.0 * (f64::from(i) + 0.5) / f64::from(STEPS));
        root.draw(&Rectangle::new(
            [(x, a), (x + W, b)],
            relevance_color(v, scale).filled(),
        ))?;
    }
    root.draw(&Rectangle::new(
        [(x, y), (x + W, y + H)],
        FRAME.stroke_width(1),
    ))?;
    for (frac, v) in [(0.0, scale), (0.5, 0.0), (1.0, -scale)] {
        let ty = y + (frac * f64::from(H)) as i32;
        root.draw(&PathElement::new(
            vec![(x + W, ty), (x + W + 4, ty)],
            BLACK.stroke_width(1),
        ))?;
        text(
            root,
            &format_tick(v),
            (x + W + 7, ty),
            13,
            HPos::Left,
            VPos::Center,
        )?;
    }
    text(
        root,
        "relevance",
        (x - 4, y + H + 10),
        14,
        HPos::Left,
        VPos::Top,
    )?;
    text(
        root,
        "(shared)",
        (x - 4, y + H + 28),
        14,
        HPos::Left,
        VPos::Top,
    )?;
    Ok(())
}

/// A tick label: 3 significant digits.
fn format_tick(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if v.abs() >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relevance_colours_are_red_for_positive_white_for_zero_blue_for_negative() {
        let check = |v: f64, scale: f64, expected: fn(RGBColor) -> bool| {
            let c = relevance_color(v, scale);
            assert!(expected(c), "{v} on {scale}: {c:?}");
        };
        check(1.0, 1.0, |c| c.0 > 100 && c.2 < 60);
        check(-1.0, 1.0, |c| c.2 > 90 && c.0 < 60);
        // RdBu's centre: a near-white, near-neutral light gray
        let light = |c: RGBColor| c.0.min(c.1).min(c.2) > 230 && c.0.max(c.1).max(c.2) < 250;
        check(0.0, 1.0, light);
        // beyond the scale is clamped; a zero scale is white
        assert_eq!(relevance_color(5.0, 1.0), relevance_color(1.0, 1.0));
        check(0.3, 0.0, light);
    }

    #[test]
    fn ticks_keep_three_significant_digits() {
        assert_eq!(format_tick(0.0), "0");
        assert_eq!(format_tick(0.1234), "0.123");
        assert_eq!(format_tick(-0.004567), "-4.57e-3");
    }
}
