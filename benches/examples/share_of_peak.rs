//! The learning step's share of the core's FMA peak, measured in interleaved
//! rounds so that both figures of a round see the same machine: on a shared
//! host whose speed moves by up to 2x from one minute to the next, criterion's
//! `agent/peak/fma` and `agent/learn-step/65-64-4`, run one after the other,
//! can land in different phases. Each round times about 10 ms of
//! `kernels::peak_fma` and then about 10 ms of `best`'s learning step (the
//! agent of the criterion bench: 60 warm-up episodes on the static world); the
//! round's share is its learning-step FLOP rate (the dense count of the bench,
//! 864,256 per step) over its peak rate.
//!
//! `cargo run --release -p pathsearch-benches --example share_of_peak -- [ROUNDS]`
use agent::kernels;
use std::hint::black_box;
use std::time::Instant;

mod common;

/// Dense floating-point operations of one `best` learning step (65-64-4, batch
/// 32): `dense_learn_flops` of benches/agent.rs.
const LEARN_FLOPS: f64 = 864_256.0;

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(40);
    let mut agent = common::trained_for("best", common::BENCH_EPISODES);
    let step = 1.0 / (1u32 << 20) as f32;
    let (peak_iters, learn_steps) = (2_000_000u64, 500u64);
    let mut rows = Vec::new();
    for _ in 0..rounds {
        let t = Instant::now();
        let (sum, flops) = kernels::peak_fma(peak_iters, black_box(1.0), black_box(step));
        let peak_s = t.elapsed().as_secs_f64();
        black_box(sum);
        let t = Instant::now();
        for _ in 0..learn_steps {
            black_box(agent.learn().expect("a step").expect("a loss"));
        }
        let learn_s = t.elapsed().as_secs_f64();
        let peak = flops as f64 / peak_s;
        let learn = LEARN_FLOPS * learn_steps as f64 / learn_s;
        rows.push((peak, learn_s / learn_steps as f64, learn / peak));
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 4], v[v.len() / 2], v[3 * v.len() / 4])
    };
    let (p25, p50, p75) = med(rows.iter().map(|r| r.0 / 1e9).collect());
    println!("kernel path {}", kernels::active_path());
    println!("peak GFLOP/s: quartiles {p25:.1} {p50:.1} {p75:.1}");
    let (l25, l50, l75) = med(rows.iter().map(|r| r.1 * 1e6).collect());
    println!("learn step us: quartiles {l25:.2} {l50:.2} {l75:.2}");
    let (s25, s50, s75) = med(rows.iter().map(|r| r.2 * 100.0).collect());
    println!("share of peak per round, %: quartiles {s25:.1} {s50:.1} {s75:.1} ({rounds} rounds)");
}
