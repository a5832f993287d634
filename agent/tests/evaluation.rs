//! The evaluator's two ways of playing a test set agree: the batched
//! [`Evaluator::run`] (every start in lockstep, one forward pass per step) is the
//! episode loop [`agent::run_episode`] played by a [`NetworkPolicy`] for each
//! start, bit for bit, for the MLP (with and without a seen map) and the
//! recurrent network.

use agent::{preset, train, Evaluation, Evaluator, NetworkPolicy, Policy, PolicyStart};
use worldgen::{TestSet, WorldSpec};

/// The network of `name` after `episodes` training episodes on the static world.
fn trained(name: &str, episodes: u32) -> agent::TrainResult {
    let mut config = preset(name).unwrap();
    config.episodes = episodes;
    config.checkpoint_every = 0;
    let world = WorldSpec::static_world().generate();
    train(&config, &[world], 5, None, |_| {}).unwrap()
}

fn check_batched_equals_episode_loop(name: &str, episodes: u32) {
    let run = trained(name, episodes);
    let config = &run.checkpoint.config;
    let net = &run.checkpoint.network;
    let world = WorldSpec::static_world().generate();
    let set = TestSet::standard();
    let ev = Evaluator::new(&set, std::slice::from_ref(&world), config).unwrap();
    for (eps, seed) in [(0.1f32, 3u64), (0.0, 0), (1.0, 9)] {
        let batched: Evaluation = ev.clone().run(net, eps, seed).unwrap();
        let looped = ev
            .run_policy(eps, seed, &mut |p: PolicyStart<'_>| {
                Box::new(NetworkPolicy::new(net, config, eps, p.rng).unwrap()) as Box<dyn Policy>
            })
            .unwrap();
        assert_eq!(batched, looped, "{name}, eps {eps}, seed {seed}");
        assert!(batched
            .episodes
            .iter()
            .all(|e| e.q_values.len() == e.steps as usize));
    }
}

#[test]
fn batched_mlp_evaluation_is_the_episode_loop_in_lockstep() {
    check_batched_equals_episode_loop("best", 60);
}

/// The seen map is fed every view in both loops: the batched lanes after each
/// step, the policy before each action.
#[test]
fn batched_seen_map_evaluation_is_the_episode_loop_in_lockstep() {
    check_batched_equals_episode_loop("seen-map", 30);
}

#[test]
fn batched_recurrent_evaluation_is_the_episode_loop_in_lockstep() {
    check_batched_equals_episode_loop("drqn", 8);
}

#[test]
fn a_network_policy_refuses_a_network_of_another_config() {
    let run = trained("best", 2);
    let other = preset("visit-trace").unwrap();
    let rng = agent::rng::stream(0, agent::rng::EVAL);
    assert!(NetworkPolicy::new(&run.checkpoint.network, &other, 0.0, rng).is_err());
}
