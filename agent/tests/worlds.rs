//! Training worlds listed in full or made one at a time ([`agent::Worlds`]):
//! the same bits either way, for the DQN runner and the actor-critic, in
//! order and drawn uniformly; made worlds are made only as episodes need
//! them.

mod common;

use agent::{preset, train_on, Config, TrainResult, WorldOrder, Worlds};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use worldgen::{Kind, World, WorldParams, WorldSpec};

fn world(i: usize) -> World {
    WorldSpec::new(Kind::OneCorner, 100 + i as u64, &WorldParams::default())
        .unwrap()
        .generate()
}

/// The DQN of `preset` made small: a 5 x 5 view, `episodes` short episodes.
fn dqn(preset_name: &str, episodes: u32, order: WorldOrder) -> Config {
    let mut c = preset(preset_name).unwrap();
    c.env.view = 5;
    c.env.max_steps = 40;
    c.episodes = episodes;
    c.checkpoint_every = episodes / 2;
    c.dqn.learning_starts = 50;
    c.world_order = order;
    c
}

/// The tests' small `a2c-gru` with short episodes, `episodes` of them.
fn a2c(episodes: u32, order: WorldOrder) -> Config {
    let mut c = common::small_a2c();
    c.env.max_steps = 40;
    c.episodes = episodes;
    c.checkpoint_every = episodes / 2;
    c.world_order = order;
    c
}

/// Trains `config` on `count` worlds, listed and made, and returns both
/// results and how many worlds the made run made.
fn both(config: &Config, count: usize, seed: u64) -> (TrainResult, TrainResult, usize) {
    let listed: Vec<World> = (0..count).map(world).collect();
    let a = train_on(config, Worlds::Listed(&listed), seed, None, |_| {}).unwrap();
    let made = Arc::new(AtomicUsize::new(0));
    let counter = Arc::clone(&made);
    let b = train_on(
        config,
        Worlds::Made {
            count,
            make: Arc::new(move |i| {
                counter.fetch_add(1, Ordering::Relaxed);
                world(i)
            }),
        },
        seed,
        None,
        |_| {},
    )
    .unwrap();
    let n = made.load(Ordering::Relaxed);
    (a, b, n)
}

fn check_same(config: &Config, count: usize, seed: u64) -> usize {
    let (a, b, made) = both(config, count, seed);
    assert_eq!(a.episodes, b.episodes);
    assert_eq!(a.checkpoint.to_bytes(), b.checkpoint.to_bytes());
    assert_eq!((a.env_steps, a.learn_steps), (b.env_steps, b.learn_steps));
    // the run learned and moved between worlds, so the check means something
    assert!(a.learn_steps > 0);
    let worlds: std::collections::BTreeSet<usize> = a.episodes.iter().map(|e| e.world).collect();
    assert!(worlds.len() > 1, "{worlds:?}");
    made
}

#[test]
fn made_worlds_train_the_dqn_as_listed_ones_bit_for_bit() {
    // in order, as fresh worlds are played: each world made once, when its
    // episode begins
    let made = check_same(&dqn("best", 24, WorldOrder::InOrder), 24, 3);
    assert_eq!(made, 24);
    // drawn uniformly from a few: made again whenever the draw changes world
    check_same(&dqn("visit-trace", 24, WorldOrder::Uniform), 4, 5);
}

#[test]
fn made_worlds_train_the_actor_critic_as_listed_ones_bit_for_bit() {
    // 3 lanes: episodes past the last reported one wrap round to the first
    // worlds and are made again
    let made = check_same(&a2c(20, WorldOrder::InOrder), 20, 7);
    assert!(made > 20, "{made}");
    check_same(&a2c(20, WorldOrder::Uniform), 3, 9);
}
