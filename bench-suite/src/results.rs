//! What a run stores: one [`SeedResult`] per seed, and the [`Summary`] over seeds.
//!
//! A run folder holds:
//! * `config.json`: the exact agent config, the training world and the test sets;
//! * `version.json`: crate version, git commit (when known), build profile, target;
//! * `seeds/SEED.json`: one [`SeedResult`] per finished seed (written atomically
//!   when the seed finishes, so a killed sweep keeps every finished seed);
//! * `summary.json`, `summary.csv`, `report.md` and the figures, rewritten from
//!   the seed files after every run or merge.
//!
//! The per-seed [`SetScore`] and per-set [`SetSummary`] (and the summary's
//! bootstrap seed) are `pathsearch-stats`'s, re-exported here.

use pathsearch_stats::mean_std;
pub use pathsearch_stats::{SetScore, SetSummary, BOOTSTRAP_SEED};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Evaluation at one checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CurvePoint {
    /// Episodes trained when evaluated.
    pub episode: u32,
    /// Environment steps trained when evaluated (absent in seed files written
    /// before it was recorded, and for reference policies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_steps: Option<u64>,
    /// Score per test set name.
    pub sets: BTreeMap<String, SetScore>,
}

/// Training statistics averaged over blocks of episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrainCurve {
    /// Episodes per block.
    pub block: u32,
    /// Share of training episodes that reached the target, per block.
    pub success: Vec<f64>,
    /// Mean episode length, per block (steps).
    pub steps: Vec<f64>,
    /// Largest |Q| seen in the block.
    pub max_q: Vec<f64>,
    /// Mean TD loss (without the L2 term) over the block's learning steps, per
    /// block; `None` for a block without any. Empty (and left out of the
    /// file) in seed results written before the field existed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loss: Vec<Option<f64>>,
    /// Mean absolute TD error over the block's learning steps, per block.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub td_abs: Vec<Option<f64>>,
    /// Learning steps in the block.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub learn_steps: Vec<u64>,
}

/// One evaluation episode kept for the figures of Fig. 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Example {
    /// Test set it comes from.
    pub set: String,
    /// The world it was played on.
    pub world: worldgen::testset::WorldSource,
    /// Index of its start in that set.
    pub start: usize,
    /// Whether it reached the target.
    pub success: bool,
    /// Positions, start first.
    pub path: Vec<[i32; 2]>,
    /// Q-values (up, down, left, right) before each step.
    pub q: Vec<[f32; 4]>,
    /// Action taken at each step (0 up, 1 down, 2 left, 3 right).
    pub actions: Vec<u8>,
}

/// Everything one training run (one seed) produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SeedResult {
    /// The run's seed.
    pub seed: u64,
    /// True when the run stopped because Q-values became NaN, infinite or exploded.
    pub diverged: bool,
    /// Episode at which it diverged.
    pub diverged_at: Option<u32>,
    /// Episodes trained.
    pub episodes: u32,
    /// Environment steps taken in training.
    pub env_steps: u64,
    /// Learning steps taken.
    pub learn_steps: u64,
    /// Wall time of training and evaluation, seconds.
    pub wall_s: f64,
    /// Largest |Q| at the end of training (overestimation shows as values above 1).
    pub final_max_q: f64,
    /// Final evaluation per test set.
    pub final_scores: BTreeMap<String, SetScore>,
    /// Evaluations at checkpoints.
    pub curve: Vec<CurvePoint>,
    /// Training statistics.
    pub train: TrainCurve,
    /// One evaluation episode for Fig. 5.
    pub example: Option<Example>,
    /// Final success from every valid start of the training world, when training
    /// used one world (the static world or a PNG file); drawn as `start_map.png`.
    /// Absent in results written before the field existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_map: Option<StartMap>,
}

/// The final network's outcome from every valid start of its one training world
/// (evaluated as the test sets are: the config's `eval_epsilon`, the run's seed),
/// as a picture of the map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StartMap {
    /// The world.
    pub world: worldgen::testset::WorldSource,
    /// One string per map row (top first), one character per cell: `1` a valid
    /// start from which the agent reached the target, `0` one from which it did
    /// not, `.` a cell that is not a valid start.
    pub rows: Vec<String>,
}

impl StartMap {
    /// The map of a `width` x `height` world from its starts and their outcomes.
    /// Starts off the map are left out.
    pub fn new(
        world: worldgen::testset::WorldSource,
        width: u32,
        height: u32,
        outcomes: impl IntoIterator<Item = (glam::IVec2, bool)>,
    ) -> StartMap {
        let (w, h) = (width as usize, height as usize);
        let mut grid = vec![vec![b'.'; w]; h];
        for (p, ok) in outcomes {
            if (0..w as i32).contains(&p.x) && (0..h as i32).contains(&p.y) {
                grid[p.y as usize][p.x as usize] = if ok { b'1' } else { b'0' };
            }
        }
        StartMap {
            world,
            rows: grid
                .into_iter()
                .map(|r| r.into_iter().map(char::from).collect())
                .collect(),
        }
    }

    /// Every start, row-major, with whether the agent reached the target from it.
    pub fn outcomes(&self) -> Vec<(glam::IVec2, bool)> {
        let mut v = Vec::new();
        for (y, row) in self.rows.iter().enumerate() {
            for (x, c) in row.bytes().enumerate() {
                if c == b'0' || c == b'1' {
                    v.push((glam::IVec2::new(x as i32, y as i32), c == b'1'));
                }
            }
        }
        v
    }

    /// True when `other` is of the same world with the same starts.
    pub fn same_starts(&self, other: &StartMap) -> bool {
        let starts = |m: &StartMap| -> Vec<glam::IVec2> {
            m.outcomes().into_iter().map(|(p, _)| p).collect()
        };
        self.world == other.world && starts(self) == starts(other)
    }
}

/// The summary of a run over all its finished seeds (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Summary {
    /// Agent name (preset or config file stem).
    pub agent: String,
    /// Seeds summarised, ascending.
    pub seeds: Vec<u64>,
    /// Seeds that diverged.
    pub diverged: Vec<u64>,
    /// Per test set.
    pub sets: BTreeMap<String, SetSummary>,
    /// Environment steps of all training runs together.
    pub env_steps: u64,
    /// Wall time of all runs together, seconds (sum over seeds; with parallel
    /// workers the elapsed time is shorter).
    pub wall_s: f64,
    /// Mean over seeds of the largest final |Q|.
    pub final_max_q_mean: f64,
    /// Crate version that produced it.
    pub version: String,
    /// Mean over seeds of each checkpoint's evaluation: (episode, set, success
    /// mean, success std, steps mean of successful episodes).
    pub curve: Vec<CurveSummary>,
}

/// One checkpoint of the learning curve, over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CurveSummary {
    /// Episodes trained.
    pub episode: u32,
    /// Test set.
    pub set: String,
    /// Mean success over seeds.
    pub success_mean: f64,
    /// Population std of success over seeds.
    pub success_std: f64,
    /// Mean over seeds of the mean steps of successful episodes (`null` if none).
    pub steps_mean: Option<f64>,
    /// Mean over seeds of the environment steps trained at this checkpoint
    /// (absent when no seed file records them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_steps_mean: Option<f64>,
}

impl Summary {
    /// Summarises finished seeds (in any order; sorted by seed here).
    pub fn new(agent: &str, results: &[SeedResult]) -> Summary {
        let mut results: Vec<&SeedResult> = results.iter().collect();
        results.sort_by_key(|r| r.seed);
        let mut names: Vec<&String> = results.iter().flat_map(|r| r.final_scores.keys()).collect();
        names.sort();
        names.dedup();
        let mut sets = BTreeMap::new();
        for name in names {
            let scores = results.iter().filter_map(|r| r.final_scores.get(name));
            sets.insert(name.clone(), SetSummary::from_scores(scores));
        }
        let max_q: Vec<f64> = results.iter().map(|r| r.final_max_q).collect();
        type Point = (Vec<f64>, Vec<f64>, Vec<f64>);
        let mut points: BTreeMap<(u32, String), Point> = BTreeMap::new();
        for r in &results {
            for c in &r.curve {
                for (set, sc) in &c.sets {
                    let e = points.entry((c.episode, set.clone())).or_default();
                    e.0.push(sc.success);
                    e.1.extend(sc.steps_success);
                    e.2.extend(c.env_steps.map(|s| s as f64));
                }
            }
        }
        let curve = points
            .into_iter()
            .map(|((episode, set), (succ, steps, env))| {
                let (m, sd) = mean_std(&succ);
                CurveSummary {
                    episode,
                    set,
                    success_mean: m,
                    success_std: sd,
                    steps_mean: (!steps.is_empty()).then(|| mean_std(&steps).0),
                    env_steps_mean: (!env.is_empty()).then(|| mean_std(&env).0),
                }
            })
            .collect();
        Summary {
            agent: agent.to_string(),
            seeds: results.iter().map(|r| r.seed).collect(),
            diverged: results
                .iter()
                .filter(|r| r.diverged)
                .map(|r| r.seed)
                .collect(),
            sets,
            env_steps: results.iter().map(|r| r.env_steps).sum(),
            wall_s: results.iter().map(|r| r.wall_s).sum(),
            final_max_q_mean: mean_std(&max_q).0,
            version: env!("CARGO_PKG_VERSION").to_string(),
            curve,
        }
    }

    /// `summary.csv`: one row per test set, written with the `csv` crate (an
    /// agent or set name with a comma or quote is quoted), values at full
    /// precision, an empty cell where no episode succeeded.
    pub fn to_csv(&self) -> anyhow::Result<Vec<u8>> {
        #[derive(Serialize)]
        struct SummaryCsvRow<'a> {
            agent: &'a str,
            set: &'a str,
            seeds: usize,
            starts: usize,
            success_mean: f64,
            success_std: f64,
            success_iqm: f64,
            success_iqm_lo: f64,
            success_iqm_hi: f64,
            steps_mean: Option<f64>,
            steps_all_mean: f64,
        }
        let rows: Vec<SummaryCsvRow> = self
            .sets
            .iter()
            .map(|(name, t)| SummaryCsvRow {
                agent: &self.agent,
                set: name,
                seeds: self.seeds.len(),
                starts: t.starts,
                success_mean: t.success_mean,
                success_std: t.success_std,
                success_iqm: t.success_iqm,
                success_iqm_lo: t.success_iqm_lo,
                success_iqm_hi: t.success_iqm_hi,
                steps_mean: t.steps_mean,
                steps_all_mean: t.steps_all_mean,
            })
            .collect();
        crate::files::to_csv(&rows)
    }

    /// The table printed after a run and put in `report.md`.
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "| test set ({} seeds) | starts | success mean ± std | IQM [95% CI] | steps (successful) | steps (all) |\n|---|---|---|---|---|---|\n",
            self.seeds.len()
        );
        for (name, t) in &self.sets {
            s += &format!(
                "| {name} | {} | {} | {} | {} | {:.1} |\n",
                t.starts,
                pm(t.success_mean, t.success_std),
                iqm_ci(t.success_iqm, t.success_iqm_lo, t.success_iqm_hi),
                t.steps_mean.map_or("-".into(), |v| format!("{v:.1}")),
                t.steps_all_mean
            );
        }
        if !self.diverged.is_empty() {
            s += &format!(
                "\nDiverged seeds (scored as trained up to divergence): {:?}\n",
                self.diverged
            );
        }
        s
    }
}

/// `0.91 ± 0.12`.
pub fn pm(mean: f64, std: f64) -> String {
    format!("{mean:.2} ± {std:.2}")
}

/// `0.93 [0.85, 0.97]`.
pub fn iqm_ci(v: f64, lo: f64, hi: f64) -> String {
    format!("{v:.2} [{lo:.2}, {hi:.2}]")
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Seed files are read back bit for bit: serde_json's default float parser
    /// is off by one ulp on some shortest representations (3 of 1,104 values of
    /// a merge changed), so the workspace enables `float_roundtrip`.
    #[test]
    fn floats_round_trip_through_json_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut bad = 0;
        for _ in 0..200_000 {
            // successes, step means and wall times: values in [0, 1000)
            let x: f64 = rng.random::<f64>() * 10f64.powi(rng.random_range(-3..4));
            let back: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
            bad += usize::from(back.to_bits() != x.to_bits());
        }
        assert_eq!(bad, 0, "{bad} of 200000 floats changed through JSON");
    }

    pub(crate) fn seed(seed: u64, success: f64, steps: Option<f64>) -> SeedResult {
        SeedResult {
            seed,
            diverged: seed == 2,
            diverged_at: None,
            episodes: 10,
            env_steps: 100,
            learn_steps: 50,
            wall_s: 1.5,
            final_max_q: 0.9,
            final_scores: [(
                "standard".to_string(),
                SetScore {
                    success,
                    steps_success: steps,
                    steps_all: 100.0,
                    starts: 33,
                },
            )]
            .into_iter()
            .collect(),
            curve: vec![],
            train: TrainCurve::default(),
            example: None,
            start_map: None,
        }
    }

    #[test]
    fn start_map_round_trips_its_outcomes_row_major() {
        use glam::IVec2;
        use worldgen::testset::WorldSource;
        let world = WorldSource::File("w.png".into());
        let given = [
            (IVec2::new(2, 1), true),
            (IVec2::new(0, 0), false),
            (IVec2::new(3, 0), true),
            (IVec2::new(9, 9), true), // off the 4 x 2 map: left out
        ];
        let m = StartMap::new(world.clone(), 4, 2, given);
        assert_eq!(m.rows, ["0..1", "..1."]);
        assert_eq!(
            m.outcomes(),
            [
                (IVec2::new(0, 0), false),
                (IVec2::new(3, 0), true),
                (IVec2::new(2, 1), true)
            ]
        );
        // the same starts with other outcomes agree; other starts or worlds do not
        let flipped = StartMap::new(
            world.clone(),
            4,
            2,
            m.outcomes().into_iter().map(|(p, ok)| (p, !ok)),
        );
        assert!(m.same_starts(&flipped));
        let fewer = StartMap::new(world, 4, 2, [(IVec2::new(0, 0), false)]);
        assert!(!m.same_starts(&fewer));
        let elsewhere = StartMap::new(WorldSource::File("v.png".into()), 4, 2, m.outcomes());
        assert!(!m.same_starts(&elsewhere));
    }

    #[test]
    fn summary_aggregates_over_seeds_in_seed_order() {
        let rs = [
            seed(3, 1.0, Some(40.0)),
            seed(1, 0.5, Some(60.0)),
            seed(2, 0.0, None),
        ];
        let s = Summary::new("best", &rs);
        assert_eq!(s.seeds, vec![1, 2, 3]);
        assert_eq!(s.diverged, vec![2]);
        let t = &s.sets["standard"];
        assert!((t.success_mean - 0.5).abs() < 1e-12);
        assert!((t.success_std - (1.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert_eq!(t.steps_mean, Some(50.0));
        assert_eq!(s.env_steps, 300);
        assert!(t.success_iqm_lo <= t.success_iqm && t.success_iqm <= t.success_iqm_hi);
        // the order results arrive in does not matter
        let mut rev = rs.to_vec();
        rev.reverse();
        assert_eq!(Summary::new("best", &rev), s);
        let csv = String::from_utf8(s.to_csv().unwrap()).unwrap();
        assert!(csv
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("best,standard,3,33,0.5,"));
        assert!(s.to_markdown().contains("0.50 ± 0.41"));
    }
}
