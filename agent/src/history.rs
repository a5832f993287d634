//! [`ActionHistory`]: the running state of a [`History`] function (II-B).

use crate::config::History;
use worldgen::task::Action;

/// The features of one episode's past actions, updated one action at a time.
///
/// Layout: rows of 4 values (Up, Down, Left, Right), row 0 first. All zeros after
/// [`ActionHistory::reset`], i.e. before an episode's first action.
#[derive(Clone, Debug)]
pub struct ActionHistory {
    kind: History,
    features: Vec<f32>,
    counts: [u32; Action::COUNT],
    taken: u32,
}

impl ActionHistory {
    /// An empty history of kind `kind`.
    pub fn new(kind: History) -> ActionHistory {
        ActionHistory {
            kind,
            features: vec![0.0; kind.features()],
            counts: [0; Action::COUNT],
            taken: 0,
        }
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
    }

    /// Records that `action` was taken.
    pub fn push(&mut self, action: Action) {
        let a = action.index();
        let f = &mut self.features;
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
    }

    /// The current features (`kind().features()` values).
    pub fn features(&self) -> &[f32] {
        &self.features
    }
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
    fn average_1_is_the_last_action() {
        assert_eq!(
            run(History::Average(1), &[Up, Down]),
            row(Down, 1.0).to_vec()
        );
    }
}
