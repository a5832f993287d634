//! [`Network`]: the Q-network of a run, the MLP ([`QNetwork`]) or the recurrent
//! one ([`GruNetwork`]), as held by a [`crate::Checkpoint`] and scored by
//! [`crate::Evaluator`].

use crate::gru::GruNetwork;
use crate::net::QNetwork;
use crate::{Config, Error};

/// A trained Q-network of either kind.
#[derive(Clone, Debug, PartialEq)]
pub enum Network {
    /// The multilayer perceptron of [`crate::Agent`].
    Mlp(QNetwork),
    /// The GRU network of [`crate::DrqnAgent`]; it carries a hidden state through
    /// an episode.
    Recurrent(GruNetwork),
}

impl Network {
    /// Sizes: the MLP's layer sizes, or `[inputs, units, outputs]` (4 Q-values,
    /// or an actor-critic's 4 logits and a value).
    pub fn sizes(&self) -> &[usize] {
        match self {
            Network::Mlp(n) => n.sizes(),
            Network::Recurrent(n) => n.sizes(),
        }
    }

    /// All parameters, flat (layout of [`QNetwork::params`] or
    /// [`GruNetwork::params`]).
    pub fn params(&self) -> &[f32] {
        match self {
            Network::Mlp(n) => n.params(),
            Network::Recurrent(n) => n.params(),
        }
    }

    /// Number of inputs (the view, then the memory features).
    pub fn input_len(&self) -> usize {
        match self {
            Network::Mlp(n) => n.input_len(),
            Network::Recurrent(n) => n.sizes()[0],
        }
    }

    /// True for the recurrent network.
    pub fn is_recurrent(&self) -> bool {
        matches!(self, Network::Recurrent(_))
    }

    /// `"mlp"` or `"recurrent"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Network::Mlp(_) => "mlp",
            Network::Recurrent(_) => "recurrent",
        }
    }

    /// Checks that the network is the one `config` describes: its kind
    /// ([`Error::NetworkKind`]), sizes ([`Error::ShapeMismatch`]) and, for the
    /// MLP, its convolutional front-end ([`Error::FrontEndMismatch`]).
    pub fn check(&self, config: &Config) -> Result<(), Error> {
        let want = kind_of(config);
        if self.kind() != want {
            return Err(Error::NetworkKind {
                expected: want,
                found: self.kind(),
            });
        }
        let sizes = config.network_sizes();
        if self.sizes() != sizes {
            return Err(Error::ShapeMismatch {
                expected: sizes,
                found: self.sizes().to_vec(),
            });
        }
        if let Network::Mlp(n) = self {
            let front = config.front_end();
            if *n.front_end() != front {
                return Err(Error::FrontEndMismatch {
                    expected: format!("{front:?}"),
                    found: format!("{:?}", n.front_end()),
                });
            }
        }
        Ok(())
    }
}

/// The network kind `config` describes: `"mlp"` or `"recurrent"`.
pub(crate) fn kind_of(config: &Config) -> &'static str {
    if config.network.recurrent.is_some() {
        "recurrent"
    } else {
        "mlp"
    }
}

impl From<QNetwork> for Network {
    fn from(n: QNetwork) -> Network {
        Network::Mlp(n)
    }
}

impl From<GruNetwork> for Network {
    fn from(n: GruNetwork) -> Network {
        Network::Recurrent(n)
    }
}
