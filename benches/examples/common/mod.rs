//! What the learning-step examples share.
use agent::{preset, run_episode, Agent, Learner};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use worldgen::task::{Env, StartSampler};
use worldgen::WorldSpec;

/// Training episodes of the criterion bench's `trained_agent`: enough that
/// the replay holds rewarding and other transitions (with `best`, 14,987 of
/// them, 3.8 MB).
pub const BENCH_EPISODES: u32 = 60;

/// An agent of preset `name` (seed 3) after `episodes` training episodes on the
/// static world ([`BENCH_EPISODES`] as the criterion bench; with `best`, 1000,
/// a whole run, leave 93,152 transitions, 23 MB, far beyond L2).
pub fn trained_for(name: &str, episodes: u32) -> Agent {
    let config = preset(name).expect("a preset");
    let mut agent = Agent::new(&config, 3).expect("an agent");
    let world = WorldSpec::static_world().generate();
    let mut env = Env::new(&world, config.env).expect("an env");
    let sampler = StartSampler::new(&world, 7, config.expansion_episodes).expect("a sampler");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for e in 0..episodes {
        agent.set_epsilon(config.epsilon.at(e, config.episodes));
        let start = sampler.sample(e, &mut rng);
        run_episode(&mut agent, &mut env, start, &mut (), &mut 0.0).expect("an episode");
    }
    agent
}
