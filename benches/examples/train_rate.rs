//! Training alone, timed: `agent::train` of a preset on the static world for
//! one seed, as `bench-suite run` trains it (the same episodes, the same
//! environment steps), with no checkpoint, final or start-map evaluation, so
//! that its environment steps per second are the same work as the PyTorch
//! peer's (`benches/peers/torch_dqn.py` times its episode loop only).
//! `benches/peers/run.sh` runs it beside the peer:
//!
//! ```sh
//! cargo run --release -p pathsearch-benches --example train_rate -- best 0..1
//! ```
//!
//! Arguments: the preset (default `best`) and the seeds (default 0), written as
//! for `bench-suite run --seeds` and read by its parser (`A..B`, `A..=B` or a
//! list like `0,3,7`), so that `run.sh` gives both the same `OURS_SEEDS`;
//! trained one after the other; one JSON line on stdout with the sums over
//! the seeds. All on one thread.

use agent::{preset, train, Event};
use worldgen::WorldSpec;

fn main() -> std::process::ExitCode {
    match run() {
        Ok(line) => {
            println!("{line}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("train_rate: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

/// The seeds, as `bench-suite run --seeds` reads them.
fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    bench_suite::args::parse_seeds(text).map_err(|e| e.to_string())
}

fn run() -> Result<String, String> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "best".into());
    let seeds = parse_seeds(&std::env::args().nth(2).unwrap_or_else(|| "0".into()))?;
    let config = preset(&name).map_err(|e| format!("{e}"))?;
    let world = WorldSpec::static_world().generate();
    let (mut episodes, mut env_steps, mut learn_steps, mut wall_s) = (0, 0u64, 0u64, 0.0f64);
    for &seed in &seeds {
        let t = std::time::Instant::now();
        let result = train(&config, std::slice::from_ref(&world), seed, None, |event| {
            if let Event::Episode(stats) = event {
                env_steps += u64::from(stats.steps);
            }
        })
        .map_err(|e| format!("{name} seed {seed}: {e}"))?;
        wall_s += t.elapsed().as_secs_f64();
        episodes += result.episodes.len();
        learn_steps += result.learn_steps;
    }
    let line = serde_json::json!({
        "preset": name,
        "seeds": seeds,
        "episodes": episodes,
        "env_steps": env_steps,
        "learn_steps": learn_steps,
        "wall_s": wall_s,
        "steps_per_s": env_steps as f64 / wall_s,
        "kernels": agent::kernels::active_path().name(),
    });
    Ok(line.to_string())
}

#[cfg(test)]
mod tests {
    use super::parse_seeds;

    fn check(text: &str, expected: Result<Vec<u64>, &str>) {
        match (parse_seeds(text), expected) {
            (Ok(r), Ok(e)) => assert_eq!(r, e, "{text}"),
            (Err(m), Err(e)) => assert!(m.contains(e), "{text}: {m}"),
            (got, want) => panic!("{text}: got {got:?}, want {want:?}"),
        }
    }

    #[test]
    fn seeds_are_read_as_bench_suite_run_reads_them() {
        check("0", Ok(vec![0]));
        check("7", Ok(vec![7]));
        check("0..20", Ok((0..20).collect()));
        check("0..=2", Ok(vec![0, 1, 2]));
        check("7,3,0", Ok(vec![0, 3, 7]));
        check("3..1", Err("is empty"));
        check("2..2", Err("is empty"));
        check("x", Err("expected A..B"));
        check("1..", Err("expected A..B"));
        check("-1", Err("expected A..B"));
    }
}
