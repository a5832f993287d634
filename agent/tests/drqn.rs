//! End-to-end tests of the recurrent learner (`drqn` preset): determinism,
//! checkpoints and evaluation of a recurrent network. Its learning regression
//! is in the slow tier (`tests/learning_drqn.rs`).

use agent::{evaluate, preset, train, Checkpoint, Config, DrqnAgent, Event, Network, TrainResult};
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

fn bits(n: &Network) -> Vec<u32> {
    n.params().iter().map(|p| p.to_bits()).collect()
}

fn run(config: &Config, seed: u64) -> TrainResult {
    train(config, &[static_world()], seed, None, |_| {}).unwrap()
}

#[test]
fn same_seed_gives_bit_identical_weights_and_another_seed_differs() {
    let config = short(20);
    let a = run(&config, 11);
    let b = run(&config, 11);
    assert!(a.checkpoint.network.is_recurrent());
    assert!(a.learn_steps > 200, "{}", a.learn_steps);
    assert!(a.episodes.iter().any(|e| e.loss_mean.is_some()));
    assert_eq!(bits(&a.checkpoint.network), bits(&b.checkpoint.network));
    assert_eq!(a.episodes, b.episodes);
    let c = run(&config, 12);
    assert_ne!(bits(&c.checkpoint.network), bits(&a.checkpoint.network));
    assert_ne!(c.episodes, a.episodes);
    // the learner moved away from its initial weights
    let init = DrqnAgent::new(&config, 11).unwrap().network().clone();
    assert_ne!(bits(&Network::Recurrent(init)), bits(&a.checkpoint.network));
}

#[test]
fn recurrent_checkpoints_round_trip_and_evaluate_as_the_network() {
    let mut config = short(10);
    config.checkpoint_every = 5;
    let world = static_world();
    let worlds = [world];
    let set = TestSet::standard();
    let mut saved = Vec::new();
    let r = train(&config, &worlds, 3, None, |e| {
        if let Event::Checkpoint { checkpoint, .. } = e {
            saved.push(checkpoint.to_bytes());
        }
    })
    .unwrap();
    assert_eq!(saved.len(), 2);
    let back = Checkpoint::from_bytes(&saved[1]).unwrap();
    assert_eq!(back, r.checkpoint);
    assert_eq!(bits(&back.network), bits(&r.checkpoint.network));
    assert_eq!(back.config.network.recurrent, config.network.recurrent);
    assert_eq!(back.to_bytes(), saved[1]);
    // evaluation: greedy actions are the argmax of the recorded Q-values, and
    // the same seed gives the same evaluation
    let ev = evaluate(&back.network, &config, &set, &worlds, 0.0, 1).unwrap();
    assert_eq!(ev.episodes.len(), set.starts.len());
    for e in &ev.episodes {
        assert_eq!(e.q_values.len(), e.steps as usize);
        for (q, a) in e.q_values.iter().zip(&e.actions) {
            assert_eq!(agent::argmax(q), a.index());
        }
    }
    let again = evaluate(&r.checkpoint.network, &config, &set, &worlds, 0.0, 1).unwrap();
    assert_eq!(again, ev);
    // a recurrent network under an MLP config (and the other way round) is refused
    let mlp = preset("best").unwrap();
    let e = evaluate(&back.network, &mlp, &set, &worlds, 0.0, 1).unwrap_err();
    assert!(matches!(e, agent::Error::NetworkKind { .. }), "{e}");
    let mlp_net = agent::Agent::new(&mlp, 1).unwrap().network().clone().into();
    let e = evaluate(&mlp_net, &config, &set, &worlds, 0.0, 1).unwrap_err();
    assert!(matches!(e, agent::Error::NetworkKind { .. }), "{e}");
}

#[test]
fn divergence_stops_a_recurrent_run_and_the_config_is_checked() {
    let mut config = short(30);
    config.divergence_q = 1e-3;
    let r = run(&config, 2);
    let d = r.diverged.clone().expect("flagged as diverged");
    assert!(d.value.abs() > 1e-3 || !d.value.is_finite());
    assert!(r.episodes.len() < 30);
    // the MLP's JSON is unchanged (no `recurrent` field) and a missing field is None
    let best = preset("best").unwrap();
    assert!(!best.to_json().contains("recurrent"));
    assert_eq!(Config::from_json("{}").unwrap().network.recurrent, None);
    let c = Config::from_json(r#"{"network": {"recurrent": {"units": 8}}}"#).unwrap();
    let rc = c.network.recurrent.clone().unwrap();
    assert_eq!((rc.units, rc.burn_in, rc.train_len), (8, 8, 16));
    assert_eq!(c.network_sizes(), vec![65, 8, 4]);
    for bad in [
        r#"{"network": {"recurrent": {"units": 0}}}"#,
        r#"{"network": {"recurrent": {"train_len": 0}}}"#,
        r#"{"network": {"recurrent": {"unit": 8}}}"#,
        // the code's replay options are not implemented by the recurrent learner
        r#"{"network": {"recurrent": {}}, "history_storage": "code"}"#,
        r#"{"network": {"recurrent": {}}, "replay": {"shrink_batches": true}}"#,
    ] {
        assert!(Config::from_json(bad).is_err(), "{bad}");
    }
    // the MLP config refuses the recurrent learner
    assert!(matches!(
        DrqnAgent::new(&best, 0),
        Err(agent::Error::Config(_))
    ));
}
