//! Configs shared by the integration tests.

use agent::{preset, Config, History, RecurrentConfig};

/// `a2c-gru` made small: 3 x 3 view, no history, 4 GRU units, 3 lanes of 5
/// steps, 30 episodes, a checkpoint every 10.
pub fn small_a2c() -> Config {
    let mut c = preset("a2c-gru").unwrap();
    c.env.view = 3;
    c.history = History::None;
    c.network.recurrent = Some(RecurrentConfig {
        units: 4,
        ..RecurrentConfig::default()
    });
    let ac = c.actor_critic.as_mut().unwrap();
    ac.envs = 3;
    ac.rollout = 5;
    c.episodes = 30;
    c.checkpoint_every = 10;
    c
}
