//! Running a sweep: [`execute`] runs the (arm, seed) jobs of one or more
//! [`Arm`]s on a rayon pool. Each job is a pure function of its arm and seed,
//! and results are gathered by seed, so the thread count never changes a
//! result.

use crate::arm::Arm;
use crate::files::{write_file, write_json};
use crate::job::run_job;
use crate::output::finish_run;
use crate::progress::Progress;
use crate::results::Summary;
use crate::seed_files::{is_packed, seeds_present};
use anyhow::{bail, Context, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What [`execute`] did.
pub struct Report<'a> {
    /// Each arm with the summary of all its finished seeds.
    pub arms: Vec<(&'a Arm, Summary)>,
    /// Jobs run now.
    pub ran: usize,
    /// Jobs skipped because their seed file existed.
    pub skipped: usize,
    /// Elapsed wall time, seconds.
    pub elapsed_s: f64,
}

/// Runs every (arm, seed) job of `arms` x `seeds` (in that order; with `shard =
/// (i, n)` only jobs `i, i + n, ...`), skipping seeds already finished, on
/// `threads` workers; then summarises each arm's folder. A packed folder
/// (`seeds.jsonl.gz`) holding every seed asked for is only re-summarised; one
/// lacking a seed is refused before anything runs (unpack it first).
pub fn execute<'a>(
    arms: &'a [Arm],
    seeds: &[u64],
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<Report<'a>> {
    let all: Vec<(usize, u64)> = (0..arms.len())
        .flat_map(|a| seeds.iter().map(move |&s| (a, s)))
        .collect();
    let mine: Vec<(usize, u64)> = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.is_none_or(|(i, n)| k % n == i))
        .map(|(_, j)| j)
        .collect();
    // a packed folder (seeds.jsonl.gz) is complete or refused: new seed files
    // are never mixed into it
    let mut packed = Vec::new();
    for arm in arms {
        packed.push(if is_packed(&arm.dir) {
            Some(seeds_present(&arm.dir)?)
        } else {
            None
        });
    }
    for &(a, s) in &mine {
        if packed[a].as_ref().is_some_and(|p| !p.contains(&s)) {
            let d = arms[a].dir.display();
            bail!("{d} is packed (seeds.jsonl.gz) and lacks seed {s}; run `bench-suite unpack {d}` before training more seeds into it");
        }
    }
    let todo: Vec<(usize, u64)> = mine
        .iter()
        .copied()
        .filter(|&(a, s)| packed[a].is_none() && !arms[a].seed_path(s).exists())
        .collect();
    let skipped = mine.len() - todo.len();
    let episodes: u64 = todo
        .iter()
        .map(|&(a, _)| arms[a].config.episodes as u64)
        .sum();
    let progress = Progress::new(todo.len(), episodes, quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let start = Instant::now();
    let job = |&(a, seed): &(usize, u64)| -> Result<()> {
        let arm = &arms[a];
        let (result, checkpoints) = run_job(arm, seed, &|n| progress.episodes(n))?;
        if arm.save_checkpoints && !checkpoints.is_empty() {
            let dir = arm.dir.join("checkpoints");
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            for (episode, bytes) in &checkpoints {
                write_file(&dir.join(format!("{seed}-{episode}.ckpt")), bytes)?;
            }
        }
        // the seed file last: its presence means the seed is complete
        write_json(&arm.seed_path(seed), &result)?;
        progress.run_done(&arm.label, seed, &result);
        Ok(())
    };
    let outcomes = in_order(&pool, &todo, job);
    progress.finish();
    for o in outcomes {
        o?;
    }
    let elapsed_s = start.elapsed().as_secs_f64();
    let mut summaries = Vec::new();
    for arm in arms {
        summaries.push((arm, finish_run(&arm.dir, &arm.label)?));
    }
    Ok(Report {
        arms: summaries,
        ran: todo.len(),
        skipped,
        elapsed_s,
    })
}

/// Runs `job` on every item of `items` on `pool`'s workers, handing the items
/// out in order to whichever worker is free (greedy list scheduling), and
/// returns the outcomes in the items' order.
///
/// Measured on a 2-core AMD EPYC (Zen 4), 20 seeds of `best`: rayon's
/// `par_iter`, which splits the list in halves and steals halves, finished in
/// 22.95 s against 42.14 s on one thread (1.84x), the per-job times summing
/// to 42.6 s; handing out jobs one at a time in order is what a makespan
/// computed from those job times assumes, 21.55 s.
fn in_order<T: Sync, R: Send>(
    pool: &rayon::ThreadPool,
    items: &[T],
    job: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    let workers = pool.current_num_threads().min(items.len());
    pool.scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|_| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = job(item);
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every item was run")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::in_order;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn in_order_returns_outcomes_in_item_order_and_starts_items_in_order() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let started = AtomicUsize::new(0);
        let items: Vec<u64> = (0..50).collect();
        let out = in_order(&pool, &items, |&x| {
            let rank = started.fetch_add(1, Ordering::SeqCst);
            // later items cannot start before earlier ones: at most one per
            // worker is ahead of its start rank
            assert!(rank + 3 > x as usize, "item {x} started {rank}th");
            std::thread::sleep(std::time::Duration::from_micros((x % 7) * 100));
            x * x
        });
        assert_eq!(out, items.iter().map(|x| x * x).collect::<Vec<_>>());
        let none: Vec<u64> = in_order(&pool, &[] as &[u64], |&x| x);
        assert!(none.is_empty());
    }
}
