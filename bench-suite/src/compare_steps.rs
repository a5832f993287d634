//! The steps side of `bench-suite compare`: how long the successful episodes
//! of each run folder are on each compared set, against the set's oracle.
//!
//! A seed's steps on a set are the mean steps of its successful episodes (the
//! report's "steps", [`pathsearch_stats::SetScore::steps_success`]); a seed
//! with no success has none and is left out. Per set this module computes:
//!
//! * per folder ([`StepsOf`]), the mean over its seeds of those steps with a
//!   95% percentile bootstrap interval (seeds resampled with replacement), the
//!   same divided by the set's oracle steps where that is known, and the
//!   set's success IQM over the folder's seeds with its interval (the other
//!   axis of the figure [`crate::compare_plot::steps`] draws);
//! * per pair of folders ([`StepsDifference`]), X's mean steps minus Y's, with
//!   a 95% interval in which X's and Y's seeds are resampled independently.
//!
//! The oracle steps of a set ([`oracle_steps`]) are the mean over its starts
//! of the shortest number of moves to the target, known for the built-in
//! sets (`worldgen testset NAME` with its defaults) whose sha256 the folders
//! record; for another set the ratio is left out.
//!
//! Every bootstrap starts from the ChaCha8 stream of the comparison's seed, as
//! the success statistics' do, and a pair is resampled in the order of its
//! folders' config sha256 (then path), so that no interval depends on the
//! order of the folders.

use crate::estimate::Estimate;
use pathsearch_stats::{iqm, mean_std, stratified_bootstrap, stratified_independent_bootstrap};
use serde::Serialize;
use worldgen::testset::{GeneratedSize, TestSet};
use worldgen::WorldParams;

/// What the steps of one run folder on one set are computed from.
#[derive(Clone, Copy, Debug)]
pub struct Folder<'a> {
    /// The folder's label in the tables.
    pub label: &'a str,
    /// The order pairs are resampled in: the folder's config sha256, then its
    /// path.
    pub key: (&'a str, &'a str),
    /// Final success rate per seed on the set.
    pub success: &'a [f64],
    /// Mean steps of the successful episodes per seed (`None`: no success);
    /// empty when the seeds give none.
    pub steps: &'a [Option<f64>],
}

/// One folder's steps on one set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepsOf {
    /// The folder's label.
    pub label: String,
    /// Seeds with at least one successful episode on the set (the runs of
    /// `steps`).
    pub seeds: usize,
    /// Mean over those seeds of the mean steps of their successful episodes,
    /// with its interval; `None` when no seed succeeded.
    pub steps: Option<Estimate>,
    /// `steps` divided by the set's oracle steps (interval included); `None`
    /// when either is unknown.
    pub per_oracle: Option<Estimate>,
    /// Interquartile mean of the folder's final success rates on this set
    /// alone, with its interval (seeds resampled with replacement).
    pub success_iqm: Estimate,
}

/// X's mean steps minus Y's on one set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepsDifference {
    /// X's label.
    pub x: String,
    /// Y's label.
    pub y: String,
    /// mean steps of X - mean steps of Y, with its interval (negative: X is
    /// shorter).
    #[serde(flatten)]
    pub difference: Estimate,
}

/// The steps of every folder on one set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SetSteps {
    /// The set's name.
    pub set: String,
    /// Mean shortest moves to the target over the set's starts, if known
    /// ([`oracle_steps`]).
    pub oracle: Option<f64>,
    /// Per folder, in input order.
    pub inputs: Vec<StepsOf>,
    /// For every pair of folders with steps, X given before Y.
    pub differences: Vec<StepsDifference>,
}

/// A goal drawn on the steps figures and checked in the tables (`compare
/// --goal SUCCESS,STEPS`): a success IQM of at least `success` with steps at
/// most `steps_per_oracle` times the oracle's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Goal {
    /// Least success IQM, in [0, 1].
    pub success: f64,
    /// Most steps as a multiple of the oracle's, finite and above 0.
    pub steps_per_oracle: f64,
}

impl Goal {
    /// Parses `SUCCESS,STEPS` (`0.9,2`), each checked.
    pub fn parse(s: &str) -> Result<Goal, String> {
        let (a, b) = s.split_once(',').ok_or(
            "expected SUCCESS,STEPS, such as 0.9,2 (success IQM >= 0.9, steps <= 2x the oracle's)",
        )?;
        let success: f64 = a
            .trim()
            .parse()
            .map_err(|_| format!("success '{a}' is not a number"))?;
        let steps_per_oracle: f64 = b
            .trim()
            .parse()
            .map_err(|_| format!("steps '{b}' is not a number"))?;
        if !(0.0..=1.0).contains(&success) {
            return Err(format!("success {success} must be in [0, 1]"));
        }
        if !(steps_per_oracle.is_finite() && steps_per_oracle > 0.0) {
            return Err(format!(
                "steps {steps_per_oracle} must be a finite multiple of the oracle's above 0"
            ));
        }
        Ok(Goal {
            success,
            steps_per_oracle,
        })
    }

    /// Whether a folder's point estimates meet the goal (never without the
    /// oracle's steps).
    pub fn met_by(&self, s: &StepsOf) -> bool {
        s.success_iqm.estimate >= self.success
            && s.per_oracle
                .is_some_and(|r| r.estimate <= self.steps_per_oracle)
    }
}

/// The mean of `tasks[0]` as the only statistic (for the bootstraps).
fn mean_of(tasks: &[Vec<f64>]) -> Vec<f64> {
    vec![mean_std(&tasks[0]).0]
}

/// The steps of `folders` on `set`, with `reps` resamples from `seed`;
/// `oracle` divides the steps where given.
pub fn set_steps(
    folders: &[Folder<'_>],
    set: &str,
    oracle: Option<f64>,
    reps: usize,
    seed: u64,
) -> SetSteps {
    // each folder's seeds with a success: their steps
    let steps: Vec<Vec<f64>> = folders
        .iter()
        .map(|f| f.steps.iter().flatten().copied().collect())
        .collect();
    let inputs = folders
        .iter()
        .zip(&steps)
        .map(|(f, s)| {
            let est = (!s.is_empty()).then(|| {
                let task = vec![s.clone()];
                let ci = stratified_bootstrap(&task, reps, seed, mean_of)[0];
                Estimate::new(mean_std(s).0, ci)
            });
            let per_oracle = est.zip(oracle).map(|(e, o)| Estimate {
                estimate: e.estimate / o,
                lo: e.lo / o,
                hi: e.hi / o,
            });
            let scores = vec![f.success.to_vec()];
            let ci = stratified_bootstrap(&scores, reps, seed, |t| vec![iqm(&t[0])])[0];
            StepsOf {
                label: f.label.to_string(),
                seeds: s.len(),
                steps: est,
                per_oracle,
                success_iqm: Estimate::new(iqm(&scores[0]), ci),
            }
        })
        .collect();
    let mut differences = Vec::new();
    for a in 0..folders.len() {
        for b in a + 1..folders.len() {
            if steps[a].is_empty() || steps[b].is_empty() {
                continue;
            }
            // resampled in the fixed order of the two folders
            let swap = folders[b].key < folders[a].key;
            let (p, q) = if swap { (b, a) } else { (a, b) };
            let diff = |x: &[Vec<f64>], y: &[Vec<f64>]| vec![mean_of(x)[0] - mean_of(y)[0]];
            let (x, y) = (vec![steps[p].clone()], vec![steps[q].clone()]);
            let (lo, hi) = stratified_independent_bootstrap(&x, &y, reps, seed, diff)[0];
            let d = diff(&x, &y)[0];
            let difference = if swap {
                Estimate {
                    estimate: -d,
                    lo: -hi,
                    hi: -lo,
                }
            } else {
                Estimate {
                    estimate: d,
                    lo,
                    hi,
                }
            };
            differences.push(StepsDifference {
                x: folders[a].label.to_string(),
                y: folders[b].label.to_string(),
                difference,
            });
        }
    }
    SetSteps {
        set: set.to_string(),
        oracle,
        inputs,
        differences,
    }
}

/// The oracle steps of the set `name` whose JSON has sha256 `sha256`: the mean
/// over its starts of the shortest number of moves to the target, when
/// `name` is a built-in set and `sha256` is that of its JSON as `worldgen
/// testset NAME` writes it (default size and parameters); `None` otherwise
/// (a set file of one's own, another size or target shape).
pub fn oracle_steps(name: &str, sha256: &str) -> Option<f64> {
    let set = TestSet::builtin(name, GeneratedSize::default(), &WorldParams::default()).ok()?;
    if worldgen::sha256_hex(set.to_json().as_bytes()) != sha256 || set.starts.is_empty() {
        return None;
    }
    let sum: u64 = set.starts.iter().map(|s| u64::from(s.distance)).sum();
    Some(sum as f64 / set.starts.len() as f64)
}

/// `63.8 [63.1, 64.5]`.
fn cell(e: &Estimate) -> String {
    format!("{:.1} [{:.1}, {:.1}]", e.estimate, e.lo, e.hi)
}

/// `2.18 [2.15, 2.20]`.
fn ratio_cell(e: &Estimate) -> String {
    format!("{:.2} [{:.2}, {:.2}]", e.estimate, e.lo, e.hi)
}

/// The steps tables of one set (markdown): per folder, then per pair; with a
/// goal, the line saying which folders meet it.
pub fn table(s: &SetSteps, goal: Option<&Goal>) -> String {
    let oracle = s
        .oracle
        .map_or("oracle steps unknown for this set".into(), |o| {
            format!("oracle: {o:.1} steps, the mean shortest route over its starts")
        });
    let mut t = format!(
        "Steps of successful episodes on {} ({oracle}): per folder the mean over its seeds with a success, 95% bootstrap interval over seeds; success IQM on this set alone.\n\n",
        s.set
    );
    t += "| agent | success IQM [95% CI] | steps [95% CI] | steps / oracle [95% CI] | seeds with a success |\n|---|---|---|---|---|\n";
    for i in &s.inputs {
        t += &format!(
            "| {} | {} | {} | {} | {} |\n",
            i.label,
            i.success_iqm.cell(),
            i.steps.as_ref().map_or("–".into(), cell),
            i.per_oracle.as_ref().map_or("–".into(), ratio_cell),
            i.seeds
        );
    }
    if let Some(g) = goal {
        let met: Vec<&str> = s
            .inputs
            .iter()
            .filter(|i| g.met_by(i))
            .map(|i| i.label.as_str())
            .collect();
        t += &format!(
            "\nGoal (success IQM at least {} with steps at most {}x the oracle's; point estimates): {}.\n",
            g.success,
            g.steps_per_oracle,
            match (s.oracle, met.is_empty()) {
                (None, _) => "not checked, the oracle steps of this set are unknown".to_string(),
                (Some(_), true) => "met by none".to_string(),
                (Some(_), false) => format!("met by {}", met.join(", ")),
            }
        );
    }
    if !s.differences.is_empty() {
        t += "\n| steps of X - steps of Y | difference [95% CI] |\n|---|---|\n";
        for d in &s.differences {
            t += &format!("| {} - {} | {} |\n", d.x, d.y, cell(&d.difference));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder `label` (sorted by `sha`) with these per-seed successes and
    /// steps.
    fn folder<'a>(
        label: &'a str,
        sha: &'a str,
        success: &'a [f64],
        steps: &'a [Option<f64>],
    ) -> Folder<'a> {
        Folder {
            label,
            key: (sha, label),
            success,
            steps,
        }
    }

    #[test]
    fn steps_are_the_mean_over_seeds_with_a_success_and_divide_by_the_oracle() {
        let a = folder("a", "1", &[0.5, 0.0, 1.0], &[Some(40.0), None, Some(60.0)]);
        let s = set_steps(&[a], "standard", Some(20.0), 500, 0);
        let i = &s.inputs[0];
        assert_eq!(i.seeds, 2, "the seed without a success has no steps");
        let steps = i.steps.unwrap();
        assert_eq!(steps.estimate, 50.0);
        assert!(steps.lo >= 40.0 && steps.hi <= 60.0 && steps.lo < 50.0 && 50.0 < steps.hi);
        let r = i.per_oracle.unwrap();
        assert_eq!(
            (r.estimate, r.lo, r.hi),
            (2.5, steps.lo / 20.0, steps.hi / 20.0)
        );
        assert_eq!(i.success_iqm.estimate, iqm(&[0.5, 0.0, 1.0]));
        let none = set_steps(
            &[folder("a", "1", &[1.0], &[Some(3.0)])],
            "standard",
            None,
            50,
            0,
        );
        assert_eq!(none.inputs[0].per_oracle, None, "no oracle, no ratio");
    }

    #[test]
    fn a_goal_is_met_by_the_folders_whose_success_and_steps_are_both_within_it() {
        let check = |s: &str, expected: Result<(f64, f64), &str>| {
            let got = Goal::parse(s).map(|g| (g.success, g.steps_per_oracle));
            match expected {
                Ok(v) => assert_eq!(got, Ok(v), "{s}"),
                Err(needle) => assert!(got.unwrap_err().contains(needle), "{s}"),
            }
        };
        check("0.9,2", Ok((0.9, 2.0)));
        check(" 1 , 1.5", Ok((1.0, 1.5)));
        check("0.9", Err("expected SUCCESS,STEPS"));
        check("1.1,2", Err("must be in [0, 1]"));
        check("NaN,2", Err("must be in [0, 1]"));
        check("0.9,0", Err("above 0"));
        check("0.9,inf", Err("above 0"));
        check("0.9,x", Err("'x' is not a number"));
        let fast = folder("fast", "1", &[0.95, 0.95], &[Some(38.0), Some(40.0)]);
        let slow = folder("slow", "2", &[0.95, 0.95], &[Some(50.0), Some(52.0)]);
        let weak = folder("weak", "3", &[0.5, 0.5], &[Some(30.0), Some(30.0)]);
        let goal = Goal::parse("0.9,2").unwrap();
        let s = set_steps(&[fast, slow, weak], "standard", Some(20.0), 100, 0);
        let met: Vec<bool> = s.inputs.iter().map(|i| goal.met_by(i)).collect();
        assert_eq!(met, [true, false, false]);
        assert!(table(&s, Some(&goal))
            .contains("steps at most 2x the oracle's; point estimates): met by fast."));
        let unknown = SetSteps { oracle: None, ..s };
        assert!(table(&unknown, Some(&goal))
            .contains("not checked, the oracle steps of this set are unknown"));
    }

    #[test]
    fn a_folder_without_a_success_has_no_steps_and_no_difference() {
        let a = folder("a", "1", &[0.0, 0.0], &[None, None]);
        let b = folder("b", "2", &[1.0, 1.0], &[Some(10.0), Some(12.0)]);
        let s = set_steps(&[a, b], "standard", Some(5.0), 100, 0);
        assert_eq!((s.inputs[0].steps, s.inputs[0].per_oracle), (None, None));
        assert!(s.differences.is_empty());
        assert!(table(&s, None).contains("| a | 0.000 [0.000, 0.000] | – | – | 0 |"));
    }

    #[test]
    fn the_difference_of_a_pair_does_not_depend_on_the_order_of_the_folders() {
        let a = folder(
            "a",
            "1",
            &[1.0; 4],
            &[Some(30.0), Some(34.0), Some(31.0), Some(33.0)],
        );
        let b = folder("b", "2", &[1.0; 3], &[Some(40.0), Some(45.0), Some(41.0)]);
        let ab = set_steps(&[a, b], "standard", None, 400, 3);
        let ba = set_steps(&[b, a], "standard", None, 400, 3);
        let (d, e) = (ab.differences[0].difference, ba.differences[0].difference);
        assert_eq!(
            (ab.differences[0].x.as_str(), ba.differences[0].x.as_str()),
            ("a", "b")
        );
        assert_eq!(d.estimate, 32.0 - 42.0);
        assert_eq!((d.estimate, d.lo, d.hi), (-e.estimate, -e.hi, -e.lo));
        assert!(d.lo < d.estimate && d.estimate < d.hi && d.hi < 0.0);
        // a folder's own interval is the same beside any other folder
        assert_eq!(ab.inputs[0], ba.inputs[1]);
    }

    #[test]
    fn the_oracle_of_a_built_in_set_is_its_mean_shortest_route_and_only_for_its_own_bytes() {
        let set =
            TestSet::builtin("corner", GeneratedSize::default(), &WorldParams::default()).unwrap();
        let sha = worldgen::sha256_hex(set.to_json().as_bytes());
        let mean = set
            .starts
            .iter()
            .map(|s| f64::from(s.distance))
            .sum::<f64>()
            / set.starts.len() as f64;
        assert_eq!(oracle_steps("corner", &sha), Some(mean));
        assert_eq!(
            oracle_steps("corner", &"0".repeat(64)),
            None,
            "another set of that name"
        );
        assert_eq!(oracle_steps("my-own-set", &sha), None);
    }
}
