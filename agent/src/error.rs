//! The crate's typed errors.

use serde::{Deserialize, Serialize};
use std::fmt;
use worldgen::task::TaskError;

/// Everything that can go wrong in this crate. Training that diverges is not an
/// error: [`crate::train`] returns a result flagged
/// [`crate::TrainResult::diverged`]; only the low-level [`crate::Agent`] methods
/// report it as [`Error::Diverged`].
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// `preset(name)` was given a name that is not a preset.
    #[error("unknown preset '{name}'; known presets: {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A configuration value is out of its range (the message names the field).
    #[error("invalid config: {0}")]
    Config(String),
    /// `seen_map.size` is even, smaller than the view or larger than the limit.
    #[error("invalid config: seen_map.size {size} must be odd, at least env.view ({view}) and at most {max}")]
    SeenMapSize {
        /// The size asked for, in cells.
        size: u32,
        /// The config's view, in cells.
        view: u32,
        /// The largest size accepted ([`crate::MAX_SEEN_MAP`]).
        max: u32,
    },
    /// A configuration could not be parsed from JSON.
    #[error("config JSON: {0}")]
    ConfigJson(String),
    /// The environment refused its parameters or a start.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// `train` was given no world.
    #[error("training needs at least one world")]
    NoWorlds,
    /// The worlds given for a test set do not match it.
    #[error("test set '{set}': {reason}")]
    WorldMismatch {
        /// The test set's name.
        set: String,
        /// What does not match.
        reason: String,
    },
    /// An observation has the wrong length for the configured view.
    #[error("observation has {got} values, the config's view needs {want}")]
    ObservationLength {
        /// Values expected (`view * view`).
        want: usize,
        /// Values given.
        got: usize,
    },
    /// An observation value cannot be stored in the replay: it is NaN, or it
    /// would be the 257th distinct value of the run's views (each view cell is
    /// stored as one byte, a code into a table of the values met; the task's
    /// scales have three values per world).
    #[error(
        "observation value {0} cannot be stored: NaN, or more than 256 distinct observation values"
    )]
    ObservationValue(f32),
    /// A network's layer sizes do not fit the config.
    #[error("network layer sizes {found:?} do not match the config's {expected:?}")]
    ShapeMismatch {
        /// Sizes the config implies (inputs, hidden..., 4).
        expected: Vec<usize>,
        /// Sizes found.
        found: Vec<usize>,
    },
    /// A network's convolutional front-end does not fit the config's
    /// `network.conv` and view.
    #[error("network front-end {found} does not match the config's {expected}")]
    FrontEndMismatch {
        /// The front-end the config implies (its `Debug` form).
        expected: String,
        /// The network's (its `Debug` form).
        found: String,
    },
    /// A network is not of the kind (MLP or recurrent) the config describes.
    #[error("network is {found}, the config describes {expected}")]
    NetworkKind {
        /// Kind the config implies: `mlp` or `recurrent`.
        expected: &'static str,
        /// Kind found.
        found: &'static str,
    },
    /// A Q-value or the loss became non-finite or exceeded the divergence bound.
    #[error("training diverged: {0}")]
    Diverged(Divergence),
    /// The agent's methods were called out of order (for example `step` before
    /// `begin_episode`).
    #[error("agent protocol: {0}")]
    Protocol(&'static str),
    /// Checkpoint bytes could not be read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// Why checkpoint bytes could not be read ([`crate::Checkpoint::from_bytes`]).
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
pub enum CheckpointError {
    /// The bytes do not start with the checkpoint magic.
    #[error("not a checkpoint (bad magic)")]
    BadMagic,
    /// The format version is not one this build reads.
    #[error("checkpoint format version {0} is not supported (this build reads versions 1 and 3)")]
    Version(u32),
    /// The bytes end before the checkpoint does.
    #[error("checkpoint truncated: {got} bytes, at least {need} needed")]
    Truncated {
        /// Bytes needed.
        need: u64,
        /// Bytes present.
        got: u64,
    },
    /// There are bytes after the end of the checkpoint.
    #[error("checkpoint has {0} trailing bytes")]
    TrailingBytes(u64),
    /// The checksum does not match the contents.
    #[error("checkpoint checksum mismatch (corrupt data)")]
    Checksum,
    /// The embedded config is not valid JSON for [`crate::Config`] or fails validation.
    #[error("checkpoint config: {0}")]
    Config(String),
    /// The stored network kind is unknown (`found` not 0 or 1) or not the one the
    /// embedded config describes (0 = MLP, 1 = recurrent).
    #[error("checkpoint network kind {found} does not match its config's kind {expected}")]
    Kind {
        /// Kind code the config implies.
        expected: u32,
        /// Kind code stored.
        found: u32,
    },
    /// The stored layer sizes or weight count do not match the embedded config.
    #[error("checkpoint network {found:?} does not match its config's layer sizes {expected:?}")]
    Shape {
        /// Sizes the config implies.
        expected: Vec<usize>,
        /// Sizes stored.
        found: Vec<usize>,
    },
    /// The stored convolutional front-end (view and layers) does not match the
    /// embedded config's.
    #[error("checkpoint front-end {found} does not match its config's {expected}")]
    FrontEnd {
        /// The front-end the config implies (its `Debug` form).
        expected: String,
        /// The front-end stored (its `Debug` form).
        found: String,
    },
}

/// Why a run was stopped as diverged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Divergence {
    /// Environment steps of the run so far (transitions seen).
    pub env_step: u64,
    /// Learning steps of the run so far.
    pub learn_step: u64,
    /// The offending value (a Q-value, target value or loss).
    pub value: f32,
    /// What it was: `q` (online Q-value), `target` (target network's Q-value) or `loss`.
    pub what: String,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} at environment step {} (learning step {})",
            self.what, self.value, self.env_step, self.learn_step
        )
    }
}
