//! [`ActionHistory`]: the agent's memory of its own moves in an episode: the
//! running state of a [`History`] function (II-B) and, optionally, the visit
//! trace ([`crate::Config::visit_trace`]), the odometry
//! ([`crate::Config::odometry`]), the frontier aim
//! ([`crate::Config::frontier_aim`]) and the seen map
//! ([`crate::Config::seen_map`]); the last two also remember the views they
//! are shown.

use crate::config::{Config, History, FRONTIER_AIM_LEN, ODOMETRY_LEN, ODOMETRY_SCALE};
use crate::seen::SeenMap;
use crate::seen_path::SeenPath;
use glam::IVec2;
use worldgen::task::Action;

/// Side of the square grid of visit stamps; positions are taken modulo this, so
/// the trace is exact while an episode stays within a square of this side minus
/// the view, i.e. on any world narrower and lower than 505 pixels (leaving the map
/// ends an episode).
const GRID: usize = 512;

/// Where the agent has been, relative to its start, by dead reckoning.
#[derive(Clone, Debug)]
struct Trace {
    /// View side, in cells.
    view: usize,
    /// Position relative to the start (x right, y down), in cells.
    pos: (i32, i32),
    /// `GRID x GRID` stamps: a cell was visited in this episode if its stamp is
    /// `stamp`. Starting a new episode bumps `stamp` instead of clearing the grid.
    stamps: Vec<u32>,
    /// Stamp of the current episode (never 0, the value of an unvisited cell).
    stamp: u32,
}

impl Trace {
    fn new(view: usize) -> Trace {
        Trace {
            view,
            pos: (0, 0),
            stamps: vec![0; GRID * GRID],
            stamp: 0,
        }
    }

    fn cell(x: i32, y: i32) -> usize {
        let m = GRID as i32 - 1;
        (y & m) as usize * GRID + (x & m) as usize
    }

    fn reset(&mut self) {
        if self.stamp == u32::MAX {
            self.stamps.fill(0);
            self.stamp = 0;
        }
        self.stamp += 1;
        self.pos = (0, 0);
        self.visit();
    }

    fn step(&mut self, action: Action) {
        let d = action.delta();
        self.pos = (self.pos.0 + d.x, self.pos.1 + d.y);
        self.visit();
    }

    fn visit(&mut self) {
        self.stamps[Trace::cell(self.pos.0, self.pos.1)] = self.stamp;
    }

    /// Writes the trace of the view around the current position, row-major with
    /// `y` down like the view itself, into `out` (`view * view` values).
    fn write(&self, out: &mut [f32]) {
        let r = (self.view / 2) as i32;
        let mut k = 0;
        for dy in -r..=r {
            for dx in -r..=r {
                let c = Trace::cell(self.pos.0 + dx, self.pos.1 + dy);
                out[k] = if self.stamps[c] == self.stamp {
                    1.0
                } else {
                    0.0
                };
                k += 1;
            }
        }
    }
}

/// The features of one episode's past actions, updated one action at a time.
///
/// Layout: the history function's rows of 4 values (Up, Down, Left, Right), row 0
/// first, then, with a visit trace, `view * view` cells (1 = visited in this
/// episode), then, with a seen map, its channels
/// ([`crate::SeenMapConfig`]). The history part is all zeros after
/// [`ActionHistory::reset`], i.e. before an episode's first action; the trace
/// then marks the start cell only.
///
/// A seen map and a frontier aim also need the views: call
/// [`ActionHistory::see`] with the observation after [`ActionHistory::reset`]
/// and after every [`ActionHistory::push`] (without either it does nothing).
#[derive(Clone, Debug)]
pub struct ActionHistory {
    kind: History,
    features: Vec<f32>,
    counts: [u32; Action::COUNT],
    taken: u32,
    trace: Option<Trace>,
    /// With [`Config::odometry`]: the displacement from the start, in cells.
    odometry: Option<(i32, i32)>,
    /// With [`Config::frontier_aim`]: the path seen and its frontier.
    aim: Option<Aim>,
    seen: Option<SeenMap>,
}

/// The running state of [`Config::frontier_aim`].
#[derive(Clone, Debug)]
struct Aim {
    /// The view's side, in cells.
    view: usize,
    /// Position relative to the start, in cells.
    pos: IVec2,
    track: SeenPath,
    /// Where its inputs start in the features.
    at: usize,
}

impl Aim {
    fn write(&self, features: &mut [f32]) {
        let out = &mut features[self.at..self.at + FRONTIER_AIM_LEN];
        match self.track.nearest(self.pos) {
            Some(c) => {
                let d = c - self.pos;
                out[0] = d.x as f32 / ODOMETRY_SCALE;
                out[1] = d.y as f32 / ODOMETRY_SCALE;
                out[2] = 0.0;
            }
            None => out.copy_from_slice(&[0.0, 0.0, 1.0]),
        }
    }
}

impl ActionHistory {
    /// An empty history of kind `kind`, without a visit trace.
    pub fn new(kind: History) -> ActionHistory {
        ActionHistory {
            kind,
            features: vec![0.0; kind.features()],
            counts: [0; Action::COUNT],
            taken: 0,
            trace: None,
            odometry: None,
            aim: None,
            seen: None,
        }
    }

    /// The memory a config asks for: its history function and, if
    /// `config.visit_trace`, a trace of the view's size, and, if
    /// `config.seen_map`, a seen map. Call [`ActionHistory::reset`] before the
    /// first episode.
    pub fn for_config(config: &Config) -> ActionHistory {
        let mut h = ActionHistory::new(config.history);
        if config.visit_trace {
            let view = config.env.view as usize;
            h.trace = Some(Trace::new(view));
        }
        if config.odometry {
            h.odometry = Some((0, 0));
        }
        if config.frontier_aim {
            let at = config.memory_len() - FRONTIER_AIM_LEN;
            h.aim = Some(Aim {
                view: config.env.view as usize,
                pos: IVec2::ZERO,
                track: SeenPath::default(),
                at,
            });
        }
        if let Some(m) = &config.seen_map {
            h.seen = Some(SeenMap::new(m, config.env.view));
        }
        if h.trace.is_some() || h.odometry.is_some() || h.aim.is_some() || h.seen.is_some() {
            h.features
                .resize(config.memory_len() + config.seen_map_len(), 0.0);
            h.reset();
        }
        h
    }

    /// The history function.
    pub fn kind(&self) -> History {
        self.kind
    }

    /// Forgets every action (start of an episode).
    pub fn reset(&mut self) {
        self.features.fill(0.0);
        self.counts = [0; Action::COUNT];
        self.taken = 0;
        let n = self.kind.features();
        let mut k = n;
        if let Some(t) = &mut self.trace {
            t.reset();
            k += t.view * t.view;
            t.write(&mut self.features[n..k]);
        }
        if let Some(o) = &mut self.odometry {
            *o = (0, 0);
            write_odometry(*o, &mut self.features[k..k + ODOMETRY_LEN]);
            k += ODOMETRY_LEN;
        }
        if let Some(a) = &mut self.aim {
            a.pos = IVec2::ZERO;
            a.track.clear();
            a.write(&mut self.features);
            k += FRONTIER_AIM_LEN;
        }
        if let Some(s) = &mut self.seen {
            s.reset();
            s.write(&mut self.features[k..]);
        }
    }

    /// Records the observation `obs` (`view * view` values) of the current
    /// position in the frontier aim and the seen map, if there are: call it
    /// after [`ActionHistory::reset`] with the episode's first observation and
    /// after each [`ActionHistory::push`] with the observation the action led
    /// to. Without either it does nothing.
    pub fn see(&mut self, obs: &[f32]) {
        if let Some(a) = &mut self.aim {
            a.track.look(obs, a.view, a.pos);
            a.write(&mut self.features);
        }
        if let Some(s) = &mut self.seen {
            s.see(obs);
            let k = self.features.len() - s.len();
            s.write(&mut self.features[k..]);
        }
    }

    /// Records that `action` was taken.
    pub fn push(&mut self, action: Action) {
        let a = action.index();
        let n = self.kind.features();
        let f = &mut self.features[..n];
        match self.kind {
            History::None => {}
            History::Last(n) => {
                f.copy_within(0..(n - 1) * 4, 4);
                f[..4].fill(0.0);
                f[a] = 1.0;
            }
            History::Sum => {
                self.counts[a] += 1;
                self.taken += 1;
                let n = self.taken as f32;
                for (v, &c) in f.iter_mut().zip(&self.counts) {
                    *v = c as f32 / n;
                }
            }
            History::NormedSum => {
                // the code's Sum.py: add the one-hot, divide by the largest (>= 1)
                f[a] += 1.0;
                let max = f.iter().copied().fold(0.0f32, f32::max);
                for v in f.iter_mut() {
                    *v /= max;
                }
            }
            History::Average(n) => {
                for j in (1..n).rev() {
                    for k in 0..4 {
                        let v = (f[j * 4 + k] + f[(j - 1) * 4 + k]) / 2.0;
                        f[j * 4 + k] = if v < crate::TINY { 0.0 } else { v };
                    }
                }
                f[..4].fill(0.0);
                f[a] = 1.0;
            }
        }
        let mut k = n;
        if let Some(t) = &mut self.trace {
            t.step(action);
            k += t.view * t.view;
            t.write(&mut self.features[n..k]);
        }
        if let Some(o) = &mut self.odometry {
            let d = action.delta();
            *o = (o.0 + d.x, o.1 + d.y);
            write_odometry(*o, &mut self.features[k..k + ODOMETRY_LEN]);
            k += ODOMETRY_LEN;
        }
        if let Some(a) = &mut self.aim {
            a.pos += action.delta();
            a.write(&mut self.features);
            k += FRONTIER_AIM_LEN;
        }
        if let Some(s) = &mut self.seen {
            s.step(action);
            s.write(&mut self.features[k..]);
        }
    }

    /// The current features (`Config::memory_len() + Config::seen_map_len()`
    /// values: history, then trace, then odometry, then frontier aim, then
    /// seen map).
    pub fn features(&self) -> &[f32] {
        &self.features
    }
}

/// The odometry inputs of a displacement `(x, y)` in cells.
fn write_odometry((x, y): (i32, i32), out: &mut [f32]) {
    out[0] = x as f32 / ODOMETRY_SCALE;
    out[1] = y as f32 / ODOMETRY_SCALE;
}

#[cfg(test)]
mod tests {
    use super::*;
    use Action::{Down, Left, Right, Up};

    fn run(kind: History, actions: &[Action]) -> Vec<f32> {
        let mut h = ActionHistory::new(kind);
        for &a in actions {
            h.push(a);
        }
        h.features().to_vec()
    }

    /// One-hot row in the order Up, Down, Left, Right, scaled by `s`.
    fn row(a: Action, s: f32) -> [f32; 4] {
        let mut r = [0.0; 4];
        r[a.index()] = s;
        r
    }

    fn add(rows: &[[f32; 4]]) -> [f32; 4] {
        let mut out = [0.0; 4];
        for r in rows {
            for k in 0..4 {
                out[k] += r[k];
            }
        }
        out
    }

    #[test]
    fn average_4_matches_the_worked_example_of_fig_2() {
        // H_i for "right, left, down, up", by hand from the rule of II-B:
        //   after right: [R, 0, 0, 0]
        //   after left:  [L, R/2, 0, 0]
        //   after down:  [D, L/2 + R/4, R/4, 0]
        //   after up:    [U, D/2 + L/4 + R/8, L/4 + R/4, R/8]
        let hi: Vec<f32> = [
            row(Up, 1.0),
            add(&[row(Down, 0.5), row(Left, 0.25), row(Right, 0.125)]),
            add(&[row(Left, 0.25), row(Right, 0.25)]),
            row(Right, 0.125),
        ]
        .concat();
        assert_eq!(run(History::Average(4), &[Right, Left, Down, Up]), hi);
        // H_{i+1} after the next "right": row j = (H_i[j] + H_i[j-1]) / 2, row 0 = R:
        //   [R, U/2 + D/4 + L/8 + R/16, D/4 + L/4 + 3R/16, L/8 + 3R/16]
        let hi1: Vec<f32> = [
            row(Right, 1.0),
            add(&[
                row(Up, 0.5),
                row(Down, 0.25),
                row(Left, 0.125),
                row(Right, 0.0625),
            ]),
            add(&[row(Down, 0.25), row(Left, 0.25), row(Right, 0.1875)]),
            add(&[row(Left, 0.125), row(Right, 0.1875)]),
        ]
        .concat();
        assert_eq!(
            run(History::Average(4), &[Right, Left, Down, Up, Right]),
            hi1
        );
        // H_0: the first action in row 0, zeros elsewhere
        assert_eq!(
            run(History::Average(4), &[Left]),
            [row(Left, 1.0), [0.0; 4], [0.0; 4], [0.0; 4]].concat()
        );
    }

    #[test]
    fn histories_are_zero_before_the_first_action_and_after_reset() {
        for kind in [
            History::None,
            History::Last(4),
            History::Sum,
            History::NormedSum,
            History::Average(4),
            History::Average(32),
        ] {
            let mut h = ActionHistory::new(kind);
            assert_eq!(h.features().len(), kind.features());
            assert!(h.features().iter().all(|&v| v == 0.0), "{kind}");
            h.push(Up);
            h.push(Right);
            h.reset();
            assert!(h.features().iter().all(|&v| v == 0.0), "{kind}");
        }
        assert!(run(History::None, &[Up, Down]).is_empty());
    }

    #[test]
    fn last_n_keeps_the_most_recent_actions_first() {
        let zero = [0.0; 4];
        assert_eq!(
            run(History::Last(4), &[Up, Down]),
            [row(Down, 1.0), row(Up, 1.0), zero, zero].concat()
        );
        assert_eq!(
            run(History::Last(2), &[Up, Down, Left, Right]),
            [row(Right, 1.0), row(Left, 1.0)].concat()
        );
        assert_eq!(run(History::Last(1), &[Up, Left]), row(Left, 1.0).to_vec());
    }

    #[test]
    fn sum_is_the_share_of_each_action() {
        assert_eq!(run(History::Sum, &[Up]), vec![1.0, 0.0, 0.0, 0.0]);
        assert_eq!(
            run(History::Sum, &[Up, Up, Right, Left]),
            vec![0.5, 0.0, 0.25, 0.25]
        );
    }

    #[test]
    fn normed_sum_adds_the_one_hot_and_divides_by_the_largest() {
        // by hand, (Up, Down, Left, Right):
        //   Up:    (1, 0, 0, 0) / 1
        //   Up:    (2, 0, 0, 0) / 2           = (1, 0, 0, 0)
        //   Right: (1, 0, 0, 1) / 1
        //   Right: (1, 0, 0, 2) / 2           = (0.5, 0, 0, 1)
        //   Left:  (0.5, 0, 1, 1) / 1
        //   Left:  (0.5, 0, 2, 1) / 2         = (0.25, 0, 1, 0.5)
        //   Down:  (0.25, 1, 1, 0.5) / 1
        let want: [[f32; 4]; 7] = [
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.5, 0.0, 0.0, 1.0],
            [0.5, 0.0, 1.0, 1.0],
            [0.25, 0.0, 1.0, 0.5],
            [0.25, 1.0, 1.0, 0.5],
        ];
        let actions = [Up, Up, Right, Right, Left, Left, Down];
        let mut h = ActionHistory::new(History::NormedSum);
        for (a, w) in actions.iter().zip(&want) {
            h.push(*a);
            assert_eq!(h.features(), w, "after {a:?}");
        }
        // not the text's sum (shares of the actions taken)
        assert_eq!(
            run(History::Sum, &actions),
            vec![2.0 / 7.0, 1.0 / 7.0, 2.0 / 7.0, 2.0 / 7.0]
        );
        assert_eq!("normed-sum".parse::<History>().unwrap(), History::NormedSum);
        assert_eq!(History::NormedSum.to_string(), "normed-sum");
        h.reset();
        assert_eq!(h.features(), &[0.0; 4]);
    }

    #[test]
    fn average_1_is_the_last_action() {
        assert_eq!(
            run(History::Average(1), &[Up, Down]),
            row(Down, 1.0).to_vec()
        );
    }

    fn traced(view: u32) -> ActionHistory {
        let c = Config {
            history: History::None,
            visit_trace: true,
            env: worldgen::task::EnvConfig {
                view,
                ..Default::default()
            },
            ..Config::default()
        };
        ActionHistory::for_config(&c)
    }

    /// The trace as rows of '#' (visited) and '.', top row first.
    fn picture(h: &ActionHistory, view: usize) -> Vec<String> {
        let t = &h.features()[h.kind().features()..];
        t.chunks(view)
            .map(|r| {
                r.iter()
                    .map(|&v| if v == 1.0 { '#' } else { '.' })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn visit_trace_marks_the_cells_walked_relative_to_the_agent() {
        let mut h = traced(5);
        assert_eq!(h.features().len(), 25);
        assert_eq!(
            picture(&h, 5),
            [".....", ".....", "..#..", ".....", "....."]
        );
        // right, right, down: the start is now 2 left and 1 up of the agent
        for a in [Right, Right, Down] {
            h.push(a);
        }
        assert_eq!(
            picture(&h, 5),
            [".....", "###..", "..#..", ".....", "....."]
        );
        // going back up over a visited cell keeps one mark per cell
        h.push(Up);
        assert_eq!(
            picture(&h, 5),
            [".....", ".....", "###..", "..#..", "....."]
        );
        // cells that leave the view are remembered and come back
        for a in [Right, Right, Right, Left, Left, Left] {
            h.push(a);
        }
        assert_eq!(
            picture(&h, 5),
            [".....", ".....", "#####", "..#..", "....."]
        );
    }

    #[test]
    fn odometry_is_the_displacement_from_the_start_after_the_trace() {
        let config = Config {
            history: History::Last(1),
            visit_trace: true,
            odometry: true,
            actor_critic: Some(Default::default()),
            env: worldgen::task::EnvConfig {
                view: 3,
                ..Default::default()
            },
            ..Config::default()
        };
        assert_eq!(config.memory_len(), 4 + 9 + ODOMETRY_LEN);
        let mut h = ActionHistory::for_config(&config);
        h.reset();
        let odo = |h: &ActionHistory| h.features()[13..15].to_vec();
        assert_eq!(odo(&h), [0.0, 0.0]);
        for a in [Right, Right, Down, Right, Up, Up, Up] {
            h.push(a);
        }
        // 3 right, 2 up
        assert_eq!(odo(&h), [3.0 / ODOMETRY_SCALE, -2.0 / ODOMETRY_SCALE]);
        // the last action's one-hot and the trace are where they were
        assert_eq!(h.features()[..4], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(h.features()[4 + 4], 1.0, "the trace marks the agent's cell");
        h.reset();
        assert_eq!(odo(&h), [0.0, 0.0]);
        assert_eq!(h.features().len(), config.memory_len());
    }

    #[test]
    fn the_frontier_aim_points_across_to_the_other_end_once_an_end_is_in_view() {
        let config = Config {
            history: History::Last(1),
            odometry: true,
            frontier_aim: true,
            actor_critic: Some(Default::default()),
            ..Config::default()
        };
        assert_eq!(config.memory_len(), 4 + ODOMETRY_LEN + FRONTIER_AIM_LEN);
        // a straight path along row 0 from x = -10 to its end at x = 5; the
        // 7 x 7 view at `pos`, relative to the start
        let view = |pos: IVec2| -> Vec<f32> {
            let mut o = vec![0.0; 49];
            for (i, v) in o.iter_mut().enumerate() {
                let c = pos + IVec2::new(i as i32 % 7 - 3, i as i32 / 7 - 3);
                if c.y == 0 && (-10..=5).contains(&c.x) {
                    *v = 0.5;
                }
            }
            o
        };
        let mut h = ActionHistory::for_config(&config);
        let aim = |h: &ActionHistory| h.features()[6..9].to_vec();
        assert_eq!(aim(&h), [0.0, 0.0, 1.0], "nothing seen yet: no frontier");
        h.see(&view(IVec2::ZERO));
        // the path leaves the view at both sides, 3 away: the first in row
        // order, the left one
        assert_eq!(aim(&h), [-3.0 / ODOMETRY_SCALE, 0.0, 0.0]);
        let mut pos = IVec2::ZERO;
        for _ in 0..3 {
            h.push(Right);
            pos.x += 1;
            h.see(&view(pos));
        }
        // at x = 3 the view shows the end at 5 and the background past it:
        // the only frontier left is where the path went on at the left, 6 back
        assert_eq!(aim(&h), [-6.0 / ODOMETRY_SCALE, 0.0, 0.0]);
        h.push(Down);
        assert_eq!(aim(&h), [-6.0 / ODOMETRY_SCALE, -1.0 / ODOMETRY_SCALE, 0.0]);
        // the odometry before it is untouched
        assert_eq!(
            h.features()[4..6],
            [3.0 / ODOMETRY_SCALE, 1.0 / ODOMETRY_SCALE]
        );
        h.reset();
        assert_eq!(aim(&h), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn the_frontier_aim_needs_the_actor_critic_learner_and_is_left_out_when_off() {
        let dqn = Config {
            frontier_aim: true,
            ..Config::default()
        };
        let e = dqn.validate().unwrap_err().to_string();
        assert!(
            e.contains("frontier_aim needs the actor-critic learner"),
            "{e}"
        );
        let a2c = Config {
            frontier_aim: true,
            ..crate::preset("a2c-gru").unwrap()
        };
        a2c.validate().unwrap();
        let on = a2c.to_json();
        assert!(on.contains("\"frontier_aim\": true"), "{on}");
        assert!(Config::from_json(&on).unwrap().frontier_aim);
        assert!(!Config::default().to_json().contains("frontier_aim"));
    }

    #[test]
    fn odometry_needs_the_actor_critic_learner() {
        let dqn = Config {
            odometry: true,
            ..Config::default()
        };
        let e = dqn.validate().unwrap_err().to_string();
        assert!(e.contains("odometry needs the actor-critic learner"), "{e}");
        let a2c = Config {
            odometry: true,
            ..crate::preset("a2c-gru").unwrap()
        };
        a2c.validate().unwrap();
        // off, it is left out of the JSON written, so configs are unchanged
        let off = serde_json::to_string(&Config::default()).unwrap();
        assert!(!off.contains("odometry"));
        let on = serde_json::to_string(&a2c).unwrap();
        let back: Config = serde_json::from_str(&on).unwrap();
        assert!(back.odometry);
    }

    #[test]
    fn visit_trace_forgets_the_last_episode_on_reset() {
        let mut h = traced(3);
        for a in [Left, Up, Right] {
            h.push(a);
        }
        h.reset();
        assert_eq!(picture(&h, 3), ["...", ".#.", "..."]);
        // the history part stays empty, and follows the trace in the features
        let mut c = Config {
            visit_trace: true,
            ..Config::default()
        };
        c.history = History::Last(1);
        let mut h = ActionHistory::for_config(&c);
        assert_eq!(h.features().len(), 4 + 49);
        h.push(Down);
        assert_eq!(&h.features()[..4], &[0.0, 1.0, 0.0, 0.0]);
        // the centre cell (3, 3) and the one above it (the start)
        assert_eq!(h.features()[4 + 3 * 7 + 3], 1.0);
        assert_eq!(h.features()[4 + 2 * 7 + 3], 1.0);
        assert_eq!(h.features()[4..].iter().sum::<f32>(), 2.0);
    }

    #[test]
    fn visit_trace_is_exact_across_the_stamp_grid_wrap() {
        // 500 moves right (the step limit) wrap the 512-cell grid of stamps; the
        // cells read (the view) never share a slot with a visited cell
        let mut h = traced(3);
        for _ in 0..500 {
            h.push(Right);
        }
        assert_eq!(picture(&h, 3), ["...", "##.", "..."]);
        h.push(Down);
        assert_eq!(picture(&h, 3), ["##.", ".#.", "..."]);
    }

    #[test]
    fn visit_trace_equals_the_positions_the_environment_visited() {
        use rand::Rng;
        use std::collections::BTreeSet;
        use worldgen::task::{Env, EnvConfig};
        let world = worldgen::WorldSpec::static_world().generate();
        let mut env = Env::new(&world, EnvConfig::default()).unwrap();
        let mut h = traced(7);
        let mut rng = crate::rng::stream(9, 0);
        for episode in 0..20 {
            let start = glam::IVec2::new(20 + episode, 40);
            env.reset(start).unwrap();
            h.reset();
            let mut seen = BTreeSet::from([(start.x, start.y)]);
            loop {
                let a = Action::from_index(rng.random_range(0..4));
                let s = env.step(a);
                h.push(a);
                let p = env.position();
                seen.insert((p.x, p.y));
                let t = h.features();
                for (k, &v) in t.iter().enumerate() {
                    let (dx, dy) = ((k % 7) as i32 - 3, (k / 7) as i32 - 3);
                    let want = seen.contains(&(p.x + dx, p.y + dy));
                    assert_eq!(v == 1.0, want, "episode {episode}, cell {k}");
                }
                if s.done() {
                    break;
                }
            }
        }
    }

    fn mapped(size: u32, view: u32) -> ActionHistory {
        let c = Config {
            history: History::None,
            seen_map: Some(crate::SeenMapConfig {
                size,
                ..Default::default()
            }),
            env: worldgen::task::EnvConfig {
                view,
                ..Default::default()
            },
            ..Config::default()
        };
        ActionHistory::for_config(&c)
    }

    /// The seen map's three channels as pictures, top row first: pixels
    /// ('.' 0, else the digit of 10 x value), seen ('#' 1) and visits ('#' 1).
    fn map_picture(h: &ActionHistory, size: usize) -> [Vec<String>; 3] {
        let m = &h.features()[h.features().len() - 3 * size * size..];
        let rows = |ch: &[f32], f: &dyn Fn(f32) -> char| -> Vec<String> {
            ch.chunks(size)
                .map(|r| r.iter().map(|&v| f(v)).collect())
                .collect()
        };
        let n = size * size;
        let digit = |v: f32| {
            if v == 0.0 {
                '.'
            } else {
                char::from_digit((v * 10.0) as u32, 10).unwrap()
            }
        };
        let flag = |v: f32| if v == 1.0 { '#' } else { '.' };
        [
            rows(&m[..n], &digit),
            rows(&m[n..2 * n], &flag),
            rows(&m[2 * n..], &flag),
        ]
    }

    /// A 3 x 3 view whose cells are 0.1 .. 0.9, row-major.
    fn ramp() -> Vec<f32> {
        (1..=9).map(|k| k as f32 / 10.0).collect()
    }

    #[test]
    fn seen_map_places_each_view_around_the_agent_and_keeps_what_left_the_window() {
        let mut h = mapped(5, 3);
        assert_eq!(h.features().len(), 3 * 25);
        // before the first view: nothing seen, the start visited
        let [p, s, v] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".....", ".....", ".....", "....."]);
        assert_eq!(s, p);
        assert_eq!(v, [".....", ".....", "..#..", ".....", "....."]);
        h.see(&ramp());
        let [p, s, _] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".123.", ".456.", ".789.", "....."]);
        assert_eq!(s, [".....", ".###.", ".###.", ".###.", "....."]);
        // one step right: the map moves left, the new view overwrites its cells
        h.push(Right);
        h.see(&[0.0; 9]);
        let [p, s, v] = map_picture(&h, 5);
        assert_eq!(p, [".....", "1....", "4....", "7....", "....."]);
        assert_eq!(s, [".....", "####.", "####.", "####.", "....."]);
        assert_eq!(v, [".....", ".....", ".##..", ".....", "....."]);
        // three more right: the first view has left the 5 x 5 window ...
        for _ in 0..3 {
            h.push(Right);
            h.see(&[0.0; 9]);
        }
        let [p, s, _] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".....", ".....", ".....", "....."]);
        assert_eq!(s, [".....", "####.", "####.", "####.", "....."]);
        // ... and comes back unchanged when the agent does (seeing nothing new)
        for _ in 0..4 {
            h.push(Left);
        }
        let [p, s, v] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".1...", ".4...", ".7...", "....."]);
        assert_eq!(s, [".....", ".####", ".####", ".####", "....."]);
        assert_eq!(v, [".....", ".....", "..###", ".....", "....."]);
    }

    #[test]
    fn seen_map_forgets_the_last_episode_on_reset() {
        let mut h = mapped(5, 3);
        h.see(&ramp());
        for a in [Up, Left, Left, Down] {
            h.push(a);
            h.see(&ramp());
        }
        h.reset();
        let [p, s, v] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".....", ".....", ".....", "....."]);
        assert_eq!(s, p);
        assert_eq!(v, [".....", ".....", "..#..", ".....", "....."]);
        h.see(&[0.5; 9]);
        let [p, s, _] = map_picture(&h, 5);
        assert_eq!(p, [".....", ".555.", ".555.", ".555.", "....."]);
        assert_eq!(s, [".....", ".###.", ".###.", ".###.", "....."]);
        // the map follows the history and the trace in the features
        let mut c = Config {
            visit_trace: true,
            seen_map: Some(crate::SeenMapConfig::default()),
            ..Config::default()
        };
        c.history = History::Last(1);
        let mut h = ActionHistory::for_config(&c);
        assert_eq!(h.features().len(), 4 + 49 + 3 * 225);
        assert_eq!(c.input_len(), 49 + h.features().len());
        h.see(&[1.0; 49]);
        h.push(Down);
        assert_eq!(&h.features()[..4], &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(h.features()[4..4 + 49].iter().sum::<f32>(), 2.0);
        let m = &h.features()[4 + 49..];
        // 7 x 7 seen, one row above the centre: pixels and seen both 49 ones
        assert_eq!(m[..225].iter().sum::<f32>(), 49.0);
        assert_eq!(m[225..450].iter().sum::<f32>(), 49.0);
        // the start's view reaches 3 rows below the start, 2 below the agent
        assert_eq!(m[225 + 9 * 15 + 7], 1.0);
        assert_eq!(m[225 + 10 * 15 + 7], 0.0);
        assert_eq!(m[225 + 3 * 15 + 7], 1.0);
        assert_eq!(m[225 + 2 * 15 + 7], 0.0);
        assert_eq!(m[450..].iter().sum::<f32>(), 2.0);
    }

    #[test]
    fn seen_map_keeps_cells_as_its_grid_grows_in_every_direction() {
        // a world of digits 1..9 at (x, y) relative to the start, seen 3 x 3
        let world = |x: i32, y: i32| ((x * 3 + y * 5).rem_euclid(9) + 1) as f32 / 10.0;
        let view = |(x, y): (i32, i32)| -> Vec<f32> {
            (0..9)
                .map(|k| world(x + k % 3 - 1, y + k / 3 - 1))
                .collect()
        };
        // 300 cells each way and back leaves the first grid (64 cells) in
        // every direction; what was seen stays, at its place
        let mut h = mapped(7, 3);
        let mut pos = (0, 0);
        h.see(&view(pos));
        let rounds = [
            (Right, Left, [0, 0, 2, 2, 2, 0, 0], "...####"),
            (Left, Right, [0, 0, 1, 1, 1, 0, 0], "#######"),
            (Down, Up, [0, 0, 1, 1, 1, 3, 3], "#######"),
            (Up, Down, [3, 3, 1, 1, 1, 3, 3], "#######"),
        ];
        for (there, back, seen_rows, visited_row) in rounds {
            for a in [there; 300].into_iter().chain([back; 300]) {
                h.push(a);
                let d = a.delta();
                pos = (pos.0 + d.x, pos.1 + d.y);
                h.see(&view(pos));
            }
            assert_eq!(pos, (0, 0));
            // seen rows: 0 none, 1 all, 2 from x = -1 on, 3 the middle three
            let seen = |x: i32, y: i32| match seen_rows[(y + 3) as usize] {
                0 => false,
                1 => true,
                2 => x >= -1,
                _ => x.abs() <= 1,
            };
            let [p, s, v] = map_picture(&h, 7);
            for y in -3..=3i32 {
                let (want_p, want_s): (String, String) = (-3..=3)
                    .map(|x| {
                        if seen(x, y) {
                            (
                                char::from_digit((world(x, y) * 10.0) as u32, 10).unwrap(),
                                '#',
                            )
                        } else {
                            ('.', '.')
                        }
                    })
                    .unzip();
                let row = (y + 3) as usize;
                assert_eq!(p[row], want_p, "{there:?}: pixels, y {y}");
                assert_eq!(s[row], want_s, "{there:?}: seen, y {y}");
            }
            // visited: the lines walked so far
            assert_eq!(v[3], format!("{visited_row:.<7}"), "{there:?}");
            let column: String = v.iter().map(|r| r.as_bytes()[3] as char).collect();
            let want = match there {
                Right | Left => "...#...",
                Down => "...####",
                Up => "#######",
            };
            assert_eq!(column, want, "{there:?}");
        }
    }

    #[test]
    fn seen_map_equals_the_worlds_pixels_at_every_cell_seen() {
        use rand::Rng;
        use std::collections::{BTreeMap, BTreeSet};
        use worldgen::task::{Env, EnvConfig, ObservationScale};
        use worldgen::{Cell, Kind, WorldParams, WorldSpec};
        let (size, view) = (15i32, 7i32);
        let c = Config {
            history: History::None,
            seen_map: Some(crate::SeenMapConfig::default()),
            env: EnvConfig {
                observation: ObservationScale::ImageMax,
                ..EnvConfig::default()
            },
            ..Config::default()
        };
        let mut h = ActionHistory::for_config(&c);
        let mut rng = crate::rng::stream(4, 0);
        let (mut checked, mut path_seen) = (0usize, 0usize);
        for seed in 0..3 {
            let world = WorldSpec::new(Kind::MultiCorner, seed, &WorldParams::default())
                .unwrap()
                .generate();
            let values = c.env.observation.values(&world);
            // the ground truth: the world's value at (x, y), background off the map
            let truth = |x: i32, y: i32| {
                let p = glam::IVec2::new(x, y);
                if !world.contains(p) {
                    return 0.0;
                }
                match world.get(p) {
                    Cell::Background => values[0],
                    Cell::Path => values[1],
                    Cell::Target => values[2],
                }
            };
            let mut env = Env::new(&world, c.env).unwrap();
            for episode in 0..10 {
                let start = glam::IVec2::new(20 + 3 * episode, 25 + 2 * episode);
                env.reset(start).unwrap();
                h.reset();
                h.see(env.observation());
                let mut seen = BTreeMap::new();
                let mut walked = BTreeSet::new();
                loop {
                    let p = env.position();
                    walked.insert((p.x, p.y));
                    let r = view / 2;
                    for y in p.y - r..=p.y + r {
                        for x in p.x - r..=p.x + r {
                            seen.insert((x, y), truth(x, y));
                        }
                    }
                    let m = h.features();
                    let n = (size * size) as usize;
                    for k in 0..n {
                        let (dx, dy) = ((k as i32 % size) - 7, (k as i32 / size) - 7);
                        let at = (p.x + dx, p.y + dy);
                        let want = seen.get(&at).copied();
                        let case = format!("world {seed}, episode {episode}, cell {k}");
                        assert_eq!(m[k].to_bits(), want.unwrap_or(0.0).to_bits(), "{case}");
                        assert_eq!(m[n + k] == 1.0, want.is_some(), "{case}");
                        assert_eq!(m[2 * n + k] == 1.0, walked.contains(&at), "{case}");
                        checked += 1;
                        path_seen += (m[k] != 0.0) as usize;
                    }
                    if env.steps() >= 200 {
                        break;
                    }
                    let a = Action::from_index(rng.random_range(0..4));
                    let s = env.step(a);
                    h.push(a);
                    h.see(env.observation());
                    if s.done() {
                        break;
                    }
                }
            }
        }
        assert!(checked > 100_000, "{checked}");
        // the walks saw the path (150/255) and the target (1), not only background
        assert!(path_seen > 1000, "{path_seen} of {checked}");
    }
}
