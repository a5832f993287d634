//! Runs `best`'s learning step in a loop, for a profiler:
//! `cargo run --release -p pathsearch-benches --example learn_profile -- 200000`;
//! then optionally a preset and the training episodes before the loop
//! (`-- 200000 best 1000`: the replay of a whole run instead of 60 episodes').

mod common;

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let name = std::env::args().nth(2).unwrap_or_else(|| "best".into());
    let episodes: u32 = std::env::args()
        .nth(3)
        .and_then(|a| a.parse().ok())
        .unwrap_or(common::BENCH_EPISODES);
    let mut agent = common::trained_for(&name, episodes);
    println!("replay: {} transitions", agent.replay().len());
    let t = std::time::Instant::now();
    let mut sum = 0.0f64;
    for _ in 0..n {
        sum += agent.learn().expect("a step").expect("a loss") as f64;
    }
    let dt = t.elapsed().as_secs_f64();
    println!(
        "{n} steps, {:.3} us/step, loss sum {sum}",
        dt / n as f64 * 1e6
    );
}
