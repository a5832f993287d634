//! Progress of a sweep on stderr: a bar with an ETA on a terminal (indicatif),
//! plain lines otherwise, nothing with `--quiet`.

use crate::results::SeedResult;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Shared by the worker threads.
pub struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    runs: usize,
    episodes: u64,
    done_runs: AtomicUsize,
    done_episodes: AtomicU64,
    start: Instant,
    last_line: Mutex<Instant>,
}

impl Progress {
    /// Progress over `runs` runs of `episodes` episodes in all.
    pub fn new(runs: usize, episodes: u64, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal && runs > 0).then(|| {
            let b = ProgressBar::with_draw_target(Some(episodes), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% episodes, ETA {eta} {msg}",
                )
                .expect("template is valid"),
            );
            b.set_message(format!("0/{runs} runs"));
            b
        });
        if !quiet && !terminal && runs > 0 {
            eprintln!("bench-suite: {runs} runs, {episodes} episodes to train");
        }
        Progress {
            bar,
            plain: !quiet && !terminal,
            runs,
            episodes,
            done_runs: AtomicUsize::new(0),
            done_episodes: AtomicU64::new(0),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    /// `n` training episodes finished (called from worker threads).
    pub fn episodes(&self, n: u64) {
        let done = self.done_episodes.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(b) = &self.bar {
            b.set_position(done);
        } else if self.plain {
            let mut last = self.last_line.lock().expect("not poisoned");
            if last.elapsed().as_secs() >= 30 {
                *last = Instant::now();
                eprintln!("bench-suite: {}", self.status(done));
            }
        }
    }

    /// A run finished.
    pub fn run_done(&self, label: &str, seed: u64, r: &SeedResult) {
        let n = self.done_runs.fetch_add(1, Ordering::Relaxed) + 1;
        let scores: Vec<String> = r
            .final_scores
            .iter()
            .map(|(k, v)| format!("{k} {:.2}", v.success))
            .collect();
        let div = if r.diverged { " DIVERGED" } else { "" };
        if let Some(b) = &self.bar {
            b.set_message(format!("{n}/{} runs", self.runs));
            b.println(format!("{label} seed {seed}: {}{div}", scores.join(", ")));
        } else if self.plain {
            let done = self.done_episodes.load(Ordering::Relaxed);
            eprintln!(
                "bench-suite: [{n}/{}] {label} seed {seed}: {}{div}; {}",
                self.runs,
                scores.join(", "),
                self.status(done)
            );
        }
    }

    fn status(&self, done: u64) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let frac = done as f64 / self.episodes.max(1) as f64;
        let eta = if frac > 0.0 { el / frac - el } else { f64::NAN };
        format!(
            "{:.0}% of episodes after {:.0} s, ETA {}",
            frac * 100.0,
            el,
            if eta.is_finite() {
                format!("{eta:.0} s")
            } else {
                "unknown".into()
            }
        )
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
