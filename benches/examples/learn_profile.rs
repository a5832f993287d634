//! Runs `best`'s learning step in a loop, for a profiler:
//! `cargo run --release -p pathsearch-benches --example learn_profile -- 200000`.
use agent::{preset, run_episode, Agent, Learner};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use worldgen::task::{Env, StartSampler};
use worldgen::WorldSpec;

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let name = std::env::args().nth(2).unwrap_or_else(|| "best".into());
    let config = preset(&name).expect("a preset");
    let mut agent = Agent::new(&config, 3).expect("an agent");
    let world = WorldSpec::static_world().generate();
    let mut env = Env::new(&world, config.env).expect("an env");
    let sampler = StartSampler::new(&world, 7, config.expansion_episodes).expect("a sampler");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for e in 0..60 {
        agent.set_epsilon(config.epsilon.at(e, config.episodes));
        let start = sampler.sample(e, &mut rng);
        run_episode(&mut agent, &mut env, start, &mut (), &mut 0.0).expect("an episode");
    }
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
