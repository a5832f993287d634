//! What the learning-step examples share.
use agent::{preset, run_episode, Agent, Learner};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use worldgen::task::{Env, StartSampler};
use worldgen::WorldSpec;

/// An agent of preset `name` (seed 3) after 60 training episodes on the static
/// world, as the criterion bench's `trained_agent` makes it, so that its replay
/// holds rewarding and other transitions.
#[allow(dead_code)] // each example compiles this module; learn_profile calls `trained_for`
pub fn trained_agent(name: &str) -> Agent {
    trained_for(name, 60)
}

/// An agent of preset `name` (seed 3) after `episodes` training episodes on the
/// static world (with `best`, 60 fill the replay with about 6,000 transitions,
/// 1.5 MB; 1000, a whole run, with about 100,000, 23 MB, far beyond L2).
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
