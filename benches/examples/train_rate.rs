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
//! Arguments: the preset (default `best`) and the seeds (`N` or `A..B`, B
//! excluded; default 0), trained one after the other; one JSON line on
//! stdout with the sums over the seeds. All on one thread.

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

/// The seeds `N` or `A..B` (B excluded, above A).
fn parse_seeds(text: &str) -> Result<std::ops::Range<u64>, String> {
    let num = |t: &str| {
        t.parse::<u64>()
            .map_err(|_| format!("seeds must be N or A..B (whole numbers), not '{text}'"))
    };
    let r = match text.split_once("..") {
        Some((a, b)) => num(a)?..num(b)?,
        None => num(text)?..num(text)? + 1,
    };
    if r.is_empty() {
        return Err(format!(
            "seeds {text} name no seed: give A..B with B above A"
        ));
    }
    Ok(r)
}

fn run() -> Result<String, String> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "best".into());
    let seeds = parse_seeds(&std::env::args().nth(2).unwrap_or_else(|| "0".into()))?;
    let config = preset(&name).map_err(|e| format!("{e}"))?;
    let world = WorldSpec::static_world().generate();
    let (mut episodes, mut env_steps, mut learn_steps, mut wall_s) = (0, 0u64, 0u64, 0.0f64);
    for seed in seeds.clone() {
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
    Ok(format!(
        "{{\"preset\": \"{name}\", \"seeds\": \"{}..{}\", \"episodes\": {episodes}, \"env_steps\": {env_steps}, \
         \"learn_steps\": {learn_steps}, \"wall_s\": {wall_s:.6}, \"steps_per_s\": {:.1}, \"kernels\": \"{}\"}}",
        seeds.start,
        seeds.end,
        env_steps as f64 / wall_s,
        agent::kernels::active_path().name(),
    ))
}

#[cfg(test)]
mod tests {
    use super::parse_seeds;

    fn check(text: &str, expected: Result<std::ops::Range<u64>, &str>) {
        match (parse_seeds(text), expected) {
            (Ok(r), Ok(e)) => assert_eq!(r, e, "{text}"),
            (Err(m), Err(e)) => assert!(m.contains(e), "{text}: {m}"),
            (got, want) => panic!("{text}: got {got:?}, want {want:?}"),
        }
    }

    #[test]
    fn seeds_are_one_number_or_a_range_with_its_end_excluded() {
        check("0", Ok(0..1));
        check("7", Ok(7..8));
        check("0..20", Ok(0..20));
        check("3..1", Err("name no seed"));
        check("2..2", Err("name no seed"));
        check("x", Err("whole numbers"));
        check("1..", Err("whole numbers"));
        check("-1", Err("whole numbers"));
    }
}
