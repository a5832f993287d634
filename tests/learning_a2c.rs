//! Slow tier (feature `slow-tests`, `./scripts/test --slow`): the learning
//! regression of the actor-critic (`a2c-gru`), 1000 episodes over 4 seeds.

use agent::{evaluate, preset, train, Config};
use worldgen::{TestSet, World, WorldSpec};

/// Success rate on `standard` (epsilon 0.1, the run's seed) after training
/// `config` on the static world with `seed`.
fn success(config: &Config, seed: u64) -> f64 {
    let worlds: [World; 1] = [WorldSpec::static_world().generate()];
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

/// Learning regression: `a2c-gru` as the preset is (1000 episodes, 16
/// environments, rollouts of 16 steps) on the static world (Fig. 1) with
/// seeds 0 to 3 (two at a time), scored on `standard` with epsilon 0.1, as
/// `bench-suite run --agent a2c-gru --seeds 0..4` does. Measured (this
/// build): 1.000, 0.848, 0.879 and 0.848, a mean of 0.894 with a standard
/// error of 0.036 (sample standard deviation 0.072 over 4); the floor is
/// that mean minus one standard error, 0.858.
#[test]
fn a2c_gru_learns_the_static_world() {
    const THRESHOLD: f64 = 0.858;
    let config = preset("a2c-gru").unwrap();
    let mut rates = Vec::new();
    for pair in [[0u64, 1], [2, 3]] {
        let got: Vec<f64> = std::thread::scope(|scope| {
            let runs: Vec<_> = pair
                .map(|seed| {
                    let config = &config;
                    scope.spawn(move || success(config, seed))
                })
                .into_iter()
                .collect();
            runs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        rates.extend(got);
    }
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    assert!(mean >= THRESHOLD, "mean success {mean:.3} from {rates:?}");
}
