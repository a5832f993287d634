//! Runs `best`'s learning step in a loop, for a profiler:
//! `cargo run --release -p pathsearch-benches --example learn_profile -- 200000`.

mod common;

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let name = std::env::args().nth(2).unwrap_or_else(|| "best".into());
    let mut agent = common::trained_agent(&name);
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
