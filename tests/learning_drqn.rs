//! Slow tier (feature `slow-tests`, `./scripts/test --slow`): the learning
//! regression of the recurrent agent (`drqn`), 300 episodes over 2 seeds.

use agent::{evaluate, preset, train, Config};
use worldgen::{TestSet, World, WorldSpec};

fn static_world() -> World {
    WorldSpec::static_world().generate()
}

/// `drqn` shortened to `episodes` episodes.
fn short(episodes: u32) -> Config {
    let mut c = preset("drqn").unwrap();
    c.episodes = episodes;
    c.expansion_episodes = episodes / 4;
    c.dqn.learning_starts = 200;
    c.checkpoint_every = 0;
    c
}

/// Success rate on `standard` (epsilon 0.1, the run's seed) after training
/// `config` with `seed`.
fn success(config: &Config, seed: u64) -> f64 {
    let worlds = [static_world()];
    let r = train(config, &worlds, seed, None, |_| {}).unwrap();
    assert!(!r.is_diverged(), "seed {seed}");
    evaluate(
        &r.checkpoint.network,
        config,
        &TestSet::standard(),
        &worlds,
        0.1,
        seed,
    )
    .unwrap()
    .success_rate
}

/// Learning regression: `drqn` (on the code-faithful `best`: the code's
/// optimiser and episode rules, textbook history storage and full batches)
/// trained for 300 episodes on the static world (Fig. 1; epsilon annealed over
/// 150, learning from step 200) with seeds 0 and 1 (run side by side), scored on
/// `standard` with epsilon 0.1. Measured (this build): seeds 0 and 1 reach 0.788
/// and 0.333, a mean of 0.561 with a standard error of 0.227 (sample standard
/// deviation 0.321 over 2); the floor is that mean minus one standard error,
/// 0.333 (with two seeds, the lower of the two).
#[test]
fn drqn_learns_the_static_world() {
    const THRESHOLD: f64 = 0.333;
    let config = short(300);
    let rates: Vec<f64> = std::thread::scope(|scope| {
        let runs: Vec<_> = [0u64, 1]
            .map(|seed| {
                let config = &config;
                scope.spawn(move || success(config, seed))
            })
            .into_iter()
            .collect();
        runs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    assert!(mean >= THRESHOLD, "mean success {mean:.3} from {rates:?}");
}
