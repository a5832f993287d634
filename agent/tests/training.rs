//! End-to-end tests of training: determinism, divergence, evaluation and
//! several worlds. The learning regressions are in the slow tier
//! (`tests/learning.rs`).

use agent::{
    evaluate, preset, train, Config, Error, EvalTarget, Event, Network, QNetwork, TrainResult,
};
use worldgen::task::Outcome;
use worldgen::{Kind, TestSet, World, WorldParams, WorldSpec};

fn static_world() -> World {
    WorldSpec::static_world().generate()
}

/// `best` shortened to `episodes` episodes (epsilon and expansion schedules
/// scale with it).
fn short(episodes: u32) -> Config {
    let mut c = preset("best").unwrap();
    c.episodes = episodes;
    c.expansion_episodes = episodes / 4;
    c.dqn.learning_starts = 200;
    c.checkpoint_every = 0;
    c
}

fn bits(n: &Network) -> Vec<u32> {
    n.params().iter().map(|p| p.to_bits()).collect()
}

/// The MLP of a network (panics on a recurrent one).
fn mlp(n: &Network) -> &QNetwork {
    match n {
        Network::Mlp(m) => m,
        Network::Recurrent(_) => panic!("not an MLP"),
    }
}

fn run(config: &Config, seed: u64) -> TrainResult {
    train(config, &[static_world()], seed, None, |_| {}).unwrap()
}

/// The agent crate uses no threads; what this guards is that a run is a pure
/// function of its config and seed: no global state (the kernel path is per
/// thread) leaks between two runs, alone or side by side on two threads.
#[test]
fn same_seed_gives_bit_identical_runs_alone_or_side_by_side_and_other_seeds_differ() {
    let config = short(30);
    let in_thread = || std::thread::scope(|s| s.spawn(|| run(&config, 11)).join().unwrap());
    let a = run(&config, 11);
    let b = in_thread();
    assert!(a.learn_steps > 1000, "{}", a.learn_steps);
    assert_eq!(bits(&a.checkpoint.network), bits(&b.checkpoint.network));
    assert_eq!(a.episodes, b.episodes);
    // and two runs side by side on two threads
    let (c, d) = std::thread::scope(|s| {
        let c = s.spawn(|| run(&config, 11));
        let d = s.spawn(|| run(&config, 11));
        (c.join().unwrap(), d.join().unwrap())
    });
    assert_eq!(bits(&c.checkpoint.network), bits(&a.checkpoint.network));
    assert_eq!(bits(&d.checkpoint.network), bits(&a.checkpoint.network));
    // another seed differs in weights and in episodes
    let e = run(&config, 12);
    assert_ne!(bits(&e.checkpoint.network), bits(&a.checkpoint.network));
    assert_ne!(e.episodes, a.episodes);
}

/// A short `conv` run (convolutional front-end) is as deterministic as `best`.
#[test]
fn conv_runs_are_bit_identical_for_a_seed_and_differ_across_seeds() {
    let mut config = short(30);
    config.network.conv = preset("conv").unwrap().network.conv;
    let a = run(&config, 11);
    let b = run(&config, 11);
    assert!(a.learn_steps > 1000, "{}", a.learn_steps);
    assert!(!a.is_diverged());
    assert_eq!(a.checkpoint.network.sizes(), &[216, 64, 4]);
    assert_eq!(mlp(&a.checkpoint.network).front_end(), &config.front_end());
    assert_eq!(bits(&a.checkpoint.network), bits(&b.checkpoint.network));
    assert_eq!(a.episodes, b.episodes);
    let c = run(&config, 12);
    assert_ne!(bits(&c.checkpoint.network), bits(&a.checkpoint.network));
    assert_ne!(c.episodes, a.episodes);
    // the conv layer learned: its weights moved from their initial values
    let init = agent::Agent::new(&config, 11).unwrap().network().clone();
    assert_ne!(bits(&init.into())[..72], bits(&a.checkpoint.network)[..72]);
}

/// A short `seen-map` run (675 more inputs, stored as codes) is as
/// deterministic as `best`, and its network takes `Config::input_len` inputs.
#[test]
fn seen_map_runs_are_bit_identical_for_a_seed_and_differ_across_seeds() {
    let mut config = short(30);
    config.seen_map = preset("seen-map").unwrap().seen_map;
    let a = run(&config, 11);
    let b = run(&config, 11);
    assert!(a.learn_steps > 1000, "{}", a.learn_steps);
    assert!(!a.is_diverged());
    assert_eq!(a.checkpoint.network.sizes(), &[49 + 16 + 675, 64, 4]);
    assert_eq!(mlp(&a.checkpoint.network).input_len(), config.input_len());
    assert_eq!(bits(&a.checkpoint.network), bits(&b.checkpoint.network));
    assert_eq!(a.episodes, b.episodes);
    let c = run(&config, 12);
    assert_ne!(bits(&c.checkpoint.network), bits(&a.checkpoint.network));
    assert_ne!(c.episodes, a.episodes);
}

#[test]
fn callbacks_get_every_episode_and_checkpoints_with_evaluations() {
    let mut config = short(20);
    config.checkpoint_every = 10;
    let world = static_world();
    let set = TestSet::standard();
    let worlds = [world.clone()];
    let mut episodes = Vec::new();
    let mut checkpoints = Vec::new();
    let eval = EvalTarget {
        set: &set,
        worlds: &worlds,
    };
    let r = train(&config, &worlds, 5, Some(eval), |e| match e {
        Event::Episode(s) => episodes.push(s.clone()),
        Event::Checkpoint {
            checkpoint,
            evaluation,
        } => checkpoints.push((checkpoint.clone(), evaluation.unwrap().clone())),
    })
    .unwrap();
    assert_eq!(episodes, r.episodes);
    assert_eq!(episodes.len(), 20);
    for (i, e) in episodes.iter().enumerate() {
        assert_eq!(e.episode, i as u32);
        assert_eq!(e.success, e.outcome == Outcome::Target);
        assert!(e.steps >= 1 && e.steps <= 500);
        assert_eq!(e.epsilon, config.epsilon.at(i as u32, 20));
    }
    assert_eq!(episodes[0].epsilon, 1.0);
    assert!(episodes.iter().any(|e| e.loss_mean.is_some()));
    assert_eq!(checkpoints.len(), 2);
    assert_eq!(checkpoints[0].0.episode, 10);
    assert_eq!(checkpoints[1].0.episode, 20);
    assert_eq!(checkpoints[1].0.network, r.checkpoint.network);
    // the evaluation at a checkpoint is evaluate() with the run's seed
    let again = evaluate(
        &checkpoints[1].0.network,
        &config,
        &set,
        &worlds,
        config.eval_epsilon,
        5,
    )
    .unwrap();
    assert_eq!(again, checkpoints[1].1);
}

#[test]
fn evaluation_records_paths_and_q_values() {
    let config = short(10);
    let r = run(&config, 1);
    let set = TestSet::standard();
    let worlds = [static_world()];
    for eps in [0.0, 0.1, 1.0] {
        let ev = evaluate(&r.checkpoint.network, &config, &set, &worlds, eps, 3).unwrap();
        assert_eq!(ev.episodes.len(), set.starts.len());
        for (e, s) in ev.episodes.iter().zip(&set.starts) {
            assert_eq!(e.start, (s.x, s.y));
            assert_eq!(e.path.len(), e.steps as usize + 1);
            assert_eq!(e.q_values.len(), e.steps as usize);
            assert_eq!(e.actions.len(), e.steps as usize);
            assert_eq!(e.path[0], e.start);
            for (w, a) in e.path.windows(2).zip(&e.actions) {
                let d = a.delta();
                assert_eq!((w[1].0 - w[0].0, w[1].1 - w[0].1), (d.x, d.y));
            }
            if eps == 0.0 {
                // greedy: every action is the argmax of its Q-values
                for (q, a) in e.q_values.iter().zip(&e.actions) {
                    assert_eq!(agent::argmax(q), a.index());
                }
            }
            assert_eq!(e.success, e.outcome == Outcome::Target);
        }
        let rate = ev.episodes.iter().filter(|e| e.success).count() as f64 / 33.0;
        assert_eq!(ev.success_rate, rate);
        // the same seed gives the same evaluation
        let again = evaluate(&r.checkpoint.network, &config, &set, &worlds, eps, 3).unwrap();
        assert_eq!(again, ev);
    }
    // worlds that do not match the set are refused
    let other = WorldSpec::new(Kind::OneCorner, 3, &WorldParams::default())
        .unwrap()
        .generate();
    let e = evaluate(&r.checkpoint.network, &config, &set, &[other], 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::WorldMismatch { .. }), "{e}");
    let e = evaluate(&r.checkpoint.network, &config, &set, &[], 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::WorldMismatch { .. }), "{e}");
    // a network of another shape is refused
    let mut other_config = config.clone();
    other_config.network.hidden = vec![8];
    let e = evaluate(&r.checkpoint.network, &other_config, &set, &worlds, 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { .. }), "{e}");
    // so are a conv network under a plain config and a plain one under a conv
    // config (other MLP sizes), and another front-end with the same MLP sizes
    let conv_config = preset("conv").unwrap();
    let conv_net: Network = agent::Agent::new(&conv_config, 1)
        .unwrap()
        .network()
        .clone()
        .into();
    let e = evaluate(&conv_net, &config, &set, &worlds, 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { .. }), "{e}");
    let e = evaluate(&r.checkpoint.network, &conv_config, &set, &worlds, 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { .. }), "{e}");
    let mut two = conv_config.clone();
    two.network.conv.insert(
        0,
        agent::ConvLayer {
            filters: 2,
            kernel: 1,
        },
    );
    assert_eq!(two.layer_sizes(), conv_config.layer_sizes());
    let e = evaluate(&conv_net, &two, &set, &worlds, 0.1, 3).unwrap_err();
    assert!(matches!(e, Error::FrontEndMismatch { .. }), "{e}");
    let e = agent::Agent::with_network(&two, 1, mlp(&conv_net).clone()).unwrap_err();
    assert!(matches!(e, Error::FrontEndMismatch { .. }), "{e}");
    assert!(evaluate(&conv_net, &conv_config, &set, &worlds, 0.1, 3).is_ok());
}

#[test]
fn divergence_stops_the_run_with_a_flag() {
    let mut config = short(50);
    // any |Q| above 1e-3 counts as divergence here: the first learning steps trip it
    config.divergence_q = 1e-3;
    let r = run(&config, 2);
    let d = r.diverged.clone().expect("flagged as diverged");
    assert!(d.value.abs() > 1e-3 || !d.value.is_finite());
    assert!(r.episodes.len() < 50);
    assert!(r.is_diverged());
    // a learning rate that blows the weights up is caught as well
    let mut config = short(60);
    config.optimizer.lr = 1e5;
    config.loss.l2 = 0.0;
    let r = run(&config, 2);
    assert!(r.is_diverged(), "{:?}", r.episodes.last());
}

#[test]
fn training_on_several_worlds_draws_one_per_episode() {
    let worlds: Vec<World> = (0..3)
        .map(|s| {
            WorldSpec::new(Kind::OneCorner, s, &WorldParams::default())
                .unwrap()
                .generate()
        })
        .collect();
    let config = short(30);
    let r = train(&config, &worlds, 4, None, |_| {}).unwrap();
    let mut used = [0; 3];
    for e in &r.episodes {
        used[e.world] += 1;
        assert!(worldgen::is_valid_start(
            &worlds[e.world],
            glam::IVec2::new(e.start.0, e.start.1),
            7
        ));
    }
    assert!(used.iter().all(|&n| n > 0), "{used:?}");
    assert!(matches!(
        train(&config, &[], 4, None, |_| {}),
        Err(Error::NoWorlds)
    ));
}

#[test]
fn bad_configs_are_refused() {
    let mut c = short(10);
    c.dqn.batch_size = 0;
    assert!(matches!(run_err(&c), Error::Config(_)));
    let mut c = short(10);
    c.replay.portion = 1.5;
    assert!(matches!(run_err(&c), Error::Config(_)));
    let e = Config::from_json(r#"{"episodes": 10, "epsilon": {"strat": 1}}"#).unwrap_err();
    assert!(e.to_string().contains("strat"), "{e}");
    let c = Config::from_json(r#"{"episodes": 10, "history": "last:32"}"#).unwrap();
    assert_eq!(c.history, agent::History::Last(32));
    assert_eq!(c.dqn, Config::default().dqn);
    assert!(Config::from_json(r#"{"history": "average:0"}"#).is_err());
}

fn run_err(c: &Config) -> Error {
    train(c, &[static_world()], 0, None, |_| {}).unwrap_err()
}

/// A 5-state corridor driven through the agent's own protocol (the agent never
/// sees a world): Right moves towards the goal and gives 1 when leaving the last
/// cell, Left ends the episode with 0, Up and Down stay. With a uniformly random
/// behaviour policy Q-learning must recover `Q*(k, Right) = gamma^(4 - k)`,
/// `Q*(k, Up) = Q*(k, Down) = gamma^(5 - k)` and `Q*(k, Left) = 0`: this checks
/// the pairing of `s` and `s'`, terminal targets, the target network and the loss.
#[test]
fn learns_the_exact_q_values_of_a_small_chain() {
    use agent::{Agent, EpisodeEnd, History, Learner, Policy, ReplayKind, Truncation};
    use worldgen::task::Action;
    let mut c = Config::default();
    c.env.view = 3;
    c.history = History::None;
    c.network.hidden = vec![32];
    c.replay.kind = ReplayKind::Uniform;
    c.loss.l2 = 0.0;
    c.optimizer.lr = 1e-3;
    c.dqn.target_update = 100;
    c.dqn.learning_starts = 100;
    c.dqn.truncation = Truncation::Bootstrap;
    let gamma = c.dqn.gamma;
    let obs = |k: usize| {
        let mut o = [0.0f32; 9];
        o[k] = 1.0;
        o
    };
    let mut agent = Agent::new(&c, 9).unwrap();
    while agent.env_steps() < 30_000 {
        let mut k = 0;
        agent.set_epsilon(1.0);
        let mut a = agent.begin_episode(&obs(k)).unwrap();
        for t in 1.. {
            let (next, reward, terminal) = match a {
                Action::Right if k == 4 => (k, 1.0, true),
                Action::Right => (k + 1, 0.0, false),
                Action::Left => (k, 0.0, true),
                _ => (k, 0.0, false),
            };
            k = next;
            if terminal || t == 20 {
                let end = EpisodeEnd {
                    terminated: terminal,
                    truncated: !terminal,
                    reached_target: reward > 0.0,
                };
                agent.end_episode(reward, &obs(k), end).unwrap();
                break;
            }
            a = agent.step(reward, &obs(k)).unwrap();
        }
    }
    let net = agent.network();
    let mut ws = agent::Workspace::new(net.sizes(), 1);
    for k in 0..5 {
        let mut q = [0.0f32; 4];
        net.q_values(&obs(k), &mut ws, &mut q);
        let right = gamma.powi(4 - k as i32);
        let want = [gamma * right, gamma * right, 0.0, right];
        for a in 0..4 {
            assert!(
                (q[a] - want[a]).abs() < 0.05,
                "state {k}: Q {q:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn every_preset_trains_a_few_episodes() {
    for &name in agent::preset_names() {
        let mut c = preset(name).unwrap();
        c.episodes = 6;
        c.expansion_episodes = 2;
        c.dqn.learning_starts = 100;
        c.checkpoint_every = 3;
        let mut checkpoints = 0;
        let r = train(&c, &[static_world()], 1, None, |e| {
            if let Event::Checkpoint { checkpoint, .. } = e {
                checkpoints += 1;
                let back = agent::Checkpoint::from_bytes(&checkpoint.to_bytes()).unwrap();
                assert_eq!(&back, checkpoint);
            }
        })
        .unwrap();
        assert_eq!(r.episodes.len(), 6, "{name}");
        assert_eq!(checkpoints, 2, "{name}");
        assert!(r.learn_steps > 0, "{name}");
        assert!(!r.is_diverged(), "{name}");
        assert_eq!(
            r.checkpoint.network.sizes(),
            &c.network_sizes()[..],
            "{name}"
        );
        assert_eq!(
            r.checkpoint.network.is_recurrent(),
            name == "drqn" || name.ends_with("-gru"),
            "{name}"
        );
    }
}
