//! The actor-critic through the runner: episodes, checkpoints and the
//! world and start draws as the DQN runner's, reproducible runs, checkpoints
//! that load and evaluate. (Its gradients are checked in `agent/src/a2c.rs`;
//! its learning regression is in the slow tier, `tests/learning_a2c.rs`.)

use agent::{evaluate, preset, train, Checkpoint, Event, PpoConfig, TrainResult};
use worldgen::{Kind, TestSet, World, WorldParams, WorldSpec};

mod common;
use common::small_a2c as small;

fn one_corner_worlds(n: u64) -> Vec<World> {
    (0..n)
        .map(|s| {
            WorldSpec::new(Kind::OneCorner, s, &WorldParams::default())
                .unwrap()
                .generate()
        })
        .collect()
}

/// Episode `e` of an A2C run starts in the world and at the place where
/// episode `e` of a DQN run with the same seed does; episodes come out in
/// order, each once, with a checkpoint after every `checkpoint_every`; the
/// step counts add up (regression: lanes used to go idle at the end of a
/// run, so that its last updates were on a few transitions each).
#[test]
fn episodes_start_as_the_dqn_runners_and_come_out_in_order() {
    let worlds = one_corner_worlds(5);
    let config = small();
    let (mut episodes, mut checkpoints) = (Vec::new(), Vec::new());
    let r = train(&config, &worlds, 11, None, |e| match e {
        Event::Episode(s) => episodes.push(s.clone()),
        Event::Checkpoint { checkpoint, .. } => checkpoints.push(checkpoint.episode),
    })
    .unwrap();
    assert_eq!(episodes, r.episodes);
    let idx: Vec<u32> = r.episodes.iter().map(|e| e.episode).collect();
    assert_eq!(idx, (0..config.episodes).collect::<Vec<_>>());
    assert_eq!(checkpoints, vec![10, 20, 30]);
    // lanes never idle: every update is on a full rollout of 3 x 5 steps,
    // and the episodes past the last one reported add steps of their own
    assert_eq!(r.env_steps, 15 * r.learn_steps);
    let steps: u64 = r.episodes.iter().map(|e| u64::from(e.steps)).sum();
    assert!(
        steps <= r.env_steps && r.env_steps < steps + 15 * 500,
        "{steps} {}",
        r.env_steps
    );
    assert!(r.episodes.iter().all(|e| e.epsilon == 0.0));
    // the DQN runner with the same seed and worlds
    let mut dqn = preset("best").unwrap();
    dqn.env = config.env;
    dqn.episodes = config.episodes;
    dqn.checkpoint_every = 0;
    let d = train(&dqn, &worlds, 11, None, |_| {}).unwrap();
    let place = |r: &TrainResult| -> Vec<(usize, (i32, i32))> {
        r.episodes.iter().map(|e| (e.world, e.start)).collect()
    };
    assert_eq!(place(&r), place(&d));
    assert!(place(&r).iter().any(|p| p.0 != r.episodes[0].world));
}

#[test]
fn training_is_reproducible_and_depends_on_the_seed() {
    let worlds = [WorldSpec::static_world().generate()];
    let config = small();
    let run = |seed| train(&config, &worlds, seed, None, |_| {}).unwrap();
    let (a, b, c) = (run(4), run(4), run(5));
    let bits = |r: &TrainResult| -> Vec<u32> {
        r.checkpoint
            .network
            .params()
            .iter()
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.episodes, b.episodes);
    assert_ne!(bits(&a), bits(&c));
    assert_eq!(a.checkpoint.network.sizes(), [9, 4, 5]);
}

/// Evaluates `network` on the standard set (epsilon 0.1, evaluation seed
/// `seed`) and checks that every start was played.
fn scores_every_standard_start(
    network: &agent::Network,
    config: &agent::Config,
    worlds: &[World],
    seed: u64,
) {
    let set = TestSet::standard();
    let ev = evaluate(network, config, &set, worlds, 0.1, seed).unwrap();
    assert_eq!(ev.episodes.len(), set.starts.len());
}

/// A checkpoint of an actor-critic run holds the 5-output network, loads
/// back, and evaluates on a test set; a config without `actor_critic`
/// refuses it.
#[test]
fn actor_critic_checkpoints_round_trip_and_evaluate() {
    let worlds = [WorldSpec::static_world().generate()];
    let mut config = small();
    config.env.view = 7; // the test sets' view
    let r = train(&config, &worlds, 2, None, |_| {}).unwrap();
    let bytes = r.checkpoint.to_bytes();
    let back = Checkpoint::from_bytes(&bytes).unwrap();
    assert_eq!(back, r.checkpoint);
    scores_every_standard_start(&back.network, &config, &worlds, 2);
    let mut other = config.clone();
    other.actor_critic = None;
    assert!(back.network.check(&other).is_err());
    assert!(back.network.check(&config).is_ok());
}

/// With `odometry` the network takes two inputs more, the run trains and
/// evaluates, and its checkpoint refuses a config without odometry (whose
/// input is two shorter): the inputs are part of what a network is.
#[test]
fn odometry_adds_two_inputs_and_trains() {
    let worlds = [WorldSpec::static_world().generate()];
    let mut config = small();
    config.env.view = 7;
    let plain = train(&config, &worlds, 3, None, |_| {}).unwrap();
    config.odometry = true;
    config.validate().unwrap();
    let r = train(&config, &worlds, 3, None, |_| {}).unwrap();
    assert_eq!(
        r.checkpoint.network.sizes()[0],
        plain.checkpoint.network.sizes()[0] + 2
    );
    assert_ne!(
        r.episodes, plain.episodes,
        "the inputs change what it learns"
    );
    scores_every_standard_start(&r.checkpoint.network, &config, &worlds, 3);
    let mut without = config.clone();
    without.odometry = false;
    assert!(r.checkpoint.network.check(&without).is_err());
}

/// PPO with one epoch of one minibatch and no advantage normalisation takes
/// A2C's steps: the ratio is exactly 1 on the one pass, so the clip never
/// acts and the policy gradient is `-A grad log pi`. The weights are the same
/// bits (the losses differ: PPO's policy term is `-r A`, A2C's `-A log pi`).
/// With its defaults (4 epochs of 4 minibatches) it is another run.
#[test]
fn ppo_with_one_pass_of_one_minibatch_is_a2c_bit_for_bit() {
    let worlds = [WorldSpec::static_world().generate()];
    let a2c = small();
    let mut ppo = a2c.clone();
    ppo.actor_critic.as_mut().unwrap().ppo = Some(PpoConfig {
        epochs: 1,
        minibatches: 1,
        clip: 0.2,
        normalize_advantages: false,
    });
    let bits = |r: &TrainResult| -> Vec<u32> {
        r.checkpoint
            .network
            .params()
            .iter()
            .map(|v| v.to_bits())
            .collect()
    };
    let a = train(&a2c, &worlds, 6, None, |_| {}).unwrap();
    let p = train(&ppo, &worlds, 6, None, |_| {}).unwrap();
    assert_eq!(bits(&a), bits(&p));
    assert_eq!(a.learn_steps, p.learn_steps);
    let losses = |r: &TrainResult| -> Vec<Option<u32>> {
        r.episodes
            .iter()
            .map(|e| e.loss_mean.map(f32::to_bits))
            .collect()
    };
    assert_ne!(losses(&a), losses(&p));
    let mut full = a2c.clone();
    full.actor_critic.as_mut().unwrap().ppo = Some(PpoConfig::default());
    full.actor_critic
        .as_mut()
        .unwrap()
        .ppo
        .as_mut()
        .unwrap()
        .minibatches = 3;
    let f = train(&full, &worlds, 6, None, |_| {}).unwrap();
    assert_ne!(bits(&a), bits(&f));
    // 4 epochs x 3 minibatches per rollout
    assert!(
        f.learn_steps > 10 * a.learn_steps,
        "{} {}",
        f.learn_steps,
        a.learn_steps
    );
    let again = train(&full, &worlds, 6, None, |_| {}).unwrap();
    assert_eq!(bits(&f), bits(&again));
}
