//! The DQN agent (see issue 3).
