//! [`Checkpoint`]: a network with its config, seed and episode, as bytes.
//!
//! Format (version 3, all integers little-endian). Version 1 had neither the
//! network kind nor the front-end row and is still read, as an MLP without
//! front-end; version 2 existed only on development branches and is refused.
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `PSDQNCK\0` |
//! | 4 | format version (3) |
//! | 8 | total length in bytes, checksum included |
//! | 4 | episodes completed |
//! | 8 | run seed |
//! | 4 + n | config as JSON: length n, then UTF-8 bytes |
//! | 4 | network kind: 0 = MLP ([`QNetwork`]), 1 = recurrent ([`GruNetwork`]) |
//! | 4 + 4k | sizes: count k, then each (MLP: layer sizes, [`QNetwork::sizes`]; recurrent: inputs, units, 4) |
//! | 4 + 4 + 8c | conv front-end of an MLP: view side (0 without), layer count c, then filters and kernel of each layer (0, 0 for a recurrent network) |
//! | 4 + 4m | parameters: count m, then each f32 (layout of [`QNetwork::params`] or [`GruNetwork::params`]) |
//! | 8 | FNV-1a 64 checksum of all bytes before it |
//!
//! A checkpoint holds what evaluation needs; it does not hold the optimiser state
//! or the replay, so training cannot resume from it bit for bit.

use crate::error::CheckpointError;
use crate::gru::{gru_param_count, GruNetwork};
use crate::net::{param_count, FrontEnd, QNetwork};
use crate::{Config, ConvLayer, Network};

const MAGIC: &[u8; 8] = b"PSDQNCK\0";
const VERSION: u32 = 3;
const KIND_MLP: u32 = 0;
const KIND_RECURRENT: u32 = 1;
/// Magic, version and length.
const HEADER: usize = 8 + 4 + 8;

/// A trained (or partly trained) network with what produced it.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The run's configuration.
    pub config: Config,
    /// The run's seed.
    pub seed: u64,
    /// Training episodes completed when it was taken.
    pub episode: u32,
    /// The online network.
    pub network: Network,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Checkpoint {
    /// The checkpoint as bytes (format in the module doc).
    pub fn to_bytes(&self) -> Vec<u8> {
        let config = serde_json::to_vec(&self.config).expect("a config serialises");
        let sizes = self.network.sizes();
        let params = self.network.params();
        let mut out = Vec::with_capacity(HEADER + 64 + config.len() + 4 * params.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&0u64.to_le_bytes()); // length, filled in below
        out.extend_from_slice(&self.episode.to_le_bytes());
        out.extend_from_slice(&self.seed.to_le_bytes());
        out.extend_from_slice(&(config.len() as u32).to_le_bytes());
        out.extend_from_slice(&config);
        let kind = match self.network {
            Network::Mlp(_) => KIND_MLP,
            Network::Recurrent(_) => KIND_RECURRENT,
        };
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(&(sizes.len() as u32).to_le_bytes());
        for &s in sizes {
            out.extend_from_slice(&(s as u32).to_le_bytes());
        }
        let none = FrontEnd::none();
        let front = match &self.network {
            Network::Mlp(n) => n.front_end(),
            Network::Recurrent(_) => &none,
        };
        out.extend_from_slice(&(front.view as u32).to_le_bytes());
        out.extend_from_slice(&(front.layers.len() as u32).to_le_bytes());
        for c in &front.layers {
            out.extend_from_slice(&(c.filters as u32).to_le_bytes());
            out.extend_from_slice(&(c.kernel as u32).to_le_bytes());
        }
        out.extend_from_slice(&(params.len() as u32).to_le_bytes());
        for &p in params {
            out.extend_from_slice(&p.to_le_bytes());
        }
        let total = (out.len() + 8) as u64;
        out[12..20].copy_from_slice(&total.to_le_bytes());
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// Reads a checkpoint. Corrupt, truncated or inconsistent bytes (a network that
    /// does not fit its config) give a [`CheckpointError`], never a panic.
    pub fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
        let got = bytes.len() as u64;
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            if bytes.len() < 8 && MAGIC.starts_with(bytes) {
                return Err(CheckpointError::Truncated {
                    need: HEADER as u64,
                    got,
                });
            }
            return Err(CheckpointError::BadMagic);
        }
        if bytes.len() < HEADER {
            return Err(CheckpointError::Truncated {
                need: HEADER as u64,
                got,
            });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != VERSION && version != 1 {
            return Err(CheckpointError::Version(version));
        }
        let total = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        if got < total || total < (HEADER + 8) as u64 {
            return Err(CheckpointError::Truncated {
                need: total.max((HEADER + 8) as u64),
                got,
            });
        }
        if got > total {
            return Err(CheckpointError::TrailingBytes(got - total));
        }
        let body_end = bytes.len() - 8;
        let sum = u64::from_le_bytes(bytes[body_end..].try_into().expect("8 bytes"));
        if fnv1a(&bytes[..body_end]) != sum {
            return Err(CheckpointError::Checksum);
        }
        let mut r = Reader {
            bytes: &bytes[..body_end],
            at: HEADER,
        };
        let episode = r.u32()?;
        let seed = r.u64()?;
        let n = r.u32()? as usize;
        let config_bytes = r.take(n)?;
        let config: Config = serde_json::from_slice(config_bytes)
            .map_err(|e| CheckpointError::Config(e.to_string()))?;
        config
            .validate()
            .map_err(|e| CheckpointError::Config(e.to_string()))?;
        let kind = if version == 1 { KIND_MLP } else { r.u32()? };
        let want_kind = if config.network.recurrent.is_some() {
            KIND_RECURRENT
        } else {
            KIND_MLP
        };
        if kind != want_kind {
            return Err(CheckpointError::Kind {
                expected: want_kind,
                found: kind,
            });
        }
        let k = r.u32()? as usize;
        let mut sizes = Vec::with_capacity(k.min(64));
        for _ in 0..k {
            sizes.push(r.u32()? as usize);
        }
        let expected = config.network_sizes();
        if sizes != expected {
            return Err(CheckpointError::Shape {
                expected,
                found: sizes,
            });
        }
        let mut front = FrontEnd::none();
        if version >= 3 {
            front.view = r.u32()? as usize;
            let c = r.u32()? as usize;
            for _ in 0..c {
                let filters = r.u32()? as usize;
                let kernel = r.u32()? as usize;
                front.layers.push(ConvLayer { filters, kernel });
            }
        }
        // the config's front-end is valid, so an equal one is too
        let expected_front = if kind == KIND_RECURRENT {
            FrontEnd::none()
        } else {
            config.front_end()
        };
        if front != expected_front {
            return Err(CheckpointError::FrontEnd {
                expected: format!("{expected_front:?}"),
                found: format!("{front:?}"),
            });
        }
        let m = r.u32()? as usize;
        let count = if kind == KIND_RECURRENT {
            gru_param_count(sizes[0], sizes[1], sizes[2])
        } else {
            front.param_count() + param_count(&sizes)
        };
        if m != count {
            return Err(CheckpointError::Shape {
                expected,
                found: sizes,
            });
        }
        let raw = r.take(m.checked_mul(4).ok_or(CheckpointError::Checksum)?)?;
        let params: Vec<f32> = raw
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect();
        if r.at != r.bytes.len() {
            return Err(CheckpointError::TrailingBytes(
                (r.bytes.len() - r.at) as u64,
            ));
        }
        let shape = |_| CheckpointError::Shape {
            expected: expected.clone(),
            found: sizes.clone(),
        };
        let network = if kind == KIND_RECURRENT {
            Network::Recurrent(GruNetwork::from_parts(sizes.clone(), params).map_err(shape)?)
        } else {
            Network::Mlp(
                QNetwork::from_parts_with_front_end(front, sizes.clone(), params).map_err(shape)?,
            )
        };
        Ok(Checkpoint {
            config,
            seed,
            episode,
            network,
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], CheckpointError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(e) => {
                let s = &self.bytes[self.at..e];
                self.at = e;
                Ok(s)
            }
            None => Err(CheckpointError::Truncated {
                need: (self.at as u64).saturating_add(n as u64) + 8,
                got: self.bytes.len() as u64 + 8,
            }),
        }
    }

    fn u32(&mut self) -> Result<u32, CheckpointError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }

    fn u64(&mut self) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset;

    fn sample() -> Checkpoint {
        let config = preset("best").unwrap();
        let network = QNetwork::new(&config.layer_sizes(), &mut crate::rng::stream(1, 2));
        Checkpoint {
            config,
            seed: 42,
            episode: 250,
            network: network.into(),
        }
    }

    fn recurrent_sample() -> Checkpoint {
        let config = preset("drqn").unwrap();
        let network = GruNetwork::new(config.input_len(), 64, &mut crate::rng::stream(1, 2));
        Checkpoint {
            config,
            seed: 43,
            episode: 300,
            network: network.into(),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        for c in [sample(), recurrent_sample()] {
            let b = c.to_bytes();
            let d = Checkpoint::from_bytes(&b).unwrap();
            assert_eq!(d, c);
            assert_eq!(d.to_bytes(), b);
            let bits = |n: &Network| n.params().iter().map(|p| p.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&d.network), bits(&c.network));
        }
        assert!(Checkpoint::from_bytes(&recurrent_sample().to_bytes())
            .unwrap()
            .network
            .is_recurrent());
    }

    fn conv_sample() -> Checkpoint {
        let config = preset("conv").unwrap();
        let network = QNetwork::with_front_end(
            &config.front_end(),
            &config.layer_sizes(),
            &mut crate::rng::stream(1, 2),
        );
        Checkpoint {
            config,
            seed: 43,
            episode: 100,
            network: network.into(),
        }
    }

    #[test]
    fn a_conv_network_round_trips_exactly() {
        let c = conv_sample();
        let front = |n: &Network| match n {
            Network::Mlp(m) => m.front_end().clone(),
            Network::Recurrent(_) => FrontEnd::none(),
        };
        assert!(!front(&c.network).is_empty());
        let b = c.to_bytes();
        let d = Checkpoint::from_bytes(&b).unwrap();
        assert_eq!(d, c);
        assert_eq!(front(&d.network), front(&c.network));
        assert_eq!(d.to_bytes(), b);
        for n in 0..b.len() {
            assert!(matches!(
                Checkpoint::from_bytes(&b[..n]).unwrap_err(),
                CheckpointError::Truncated { .. }
            ));
        }
    }

    #[test]
    fn a_front_end_that_does_not_fit_its_config_is_an_error() {
        // same MLP sizes (200 features + 16), other front-end
        let mut c = conv_sample();
        let other = FrontEnd::new(
            7,
            &[
                ConvLayer {
                    filters: 2,
                    kernel: 1,
                },
                ConvLayer::DEFAULT,
            ],
        )
        .unwrap();
        c.network = QNetwork::with_front_end(
            &other,
            &c.config.layer_sizes(),
            &mut crate::rng::stream(1, 2),
        )
        .into();
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert_eq!(
            e,
            CheckpointError::FrontEnd {
                expected: format!("{:?}", c.config.front_end()),
                found: format!("{other:?}"),
            }
        );
        // a conv network under a config without front-end: the sizes differ
        let mut c = conv_sample();
        c.config.network.conv.clear();
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert!(matches!(e, CheckpointError::Shape { .. }), "{e:?}");
    }

    #[test]
    fn version_1_checkpoints_are_still_read() {
        // version 1 is version 3 without the network kind (4 bytes, 0 = MLP) and
        // without the front-end row (8 zero bytes for a network without front-end)
        let c = sample();
        let b = c.to_bytes();
        let k = c.network.sizes().len();
        let config_len = u32::from_le_bytes(b[HEADER + 12..HEADER + 16].try_into().unwrap());
        let kind_at = HEADER + 16 + config_len as usize;
        assert_eq!(&b[kind_at..kind_at + 4], &[0; 4]);
        let at = kind_at + 4 + 4 + 4 * k;
        assert_eq!(&b[at..at + 8], &[0; 8]);
        let mut v1 = [&b[..kind_at], &b[kind_at + 4..at], &b[at + 8..b.len() - 8]].concat();
        v1[8..12].copy_from_slice(&1u32.to_le_bytes());
        let total = (v1.len() + 8) as u64;
        v1[12..20].copy_from_slice(&total.to_le_bytes());
        let sum = fnv1a(&v1);
        v1.extend_from_slice(&sum.to_le_bytes());
        assert_eq!(Checkpoint::from_bytes(&v1).unwrap(), c);
        assert_eq!(
            Checkpoint::from_bytes(&{
                let mut x = v1.clone();
                x[8] = 2;
                x
            })
            .unwrap_err(),
            CheckpointError::Version(2)
        );
    }

    #[test]
    fn every_truncation_is_an_error() {
        for c in [sample(), recurrent_sample()] {
            truncations_are_errors(c.to_bytes());
        }
    }

    fn truncations_are_errors(b: Vec<u8>) {
        for n in 0..b.len() {
            let e = Checkpoint::from_bytes(&b[..n]).unwrap_err();
            assert!(
                matches!(e, CheckpointError::Truncated { .. }),
                "length {n}: {e:?}"
            );
        }
        let mut longer = b.clone();
        longer.push(0);
        assert_eq!(
            Checkpoint::from_bytes(&longer).unwrap_err(),
            CheckpointError::TrailingBytes(1)
        );
    }

    #[test]
    fn corruption_is_an_error() {
        let b = recurrent_sample().to_bytes();
        for i in (0..b.len()).step_by(5) {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(Checkpoint::from_bytes(&c).is_err(), "byte {i}");
        }
        let b = sample().to_bytes();
        // flipping any byte is caught (magic, version, length or checksum)
        for i in (0..b.len()).step_by(7) {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(Checkpoint::from_bytes(&c).is_err(), "byte {i}");
        }
        let mut c = b.clone();
        c[0] = b'X';
        assert_eq!(
            Checkpoint::from_bytes(&c).unwrap_err(),
            CheckpointError::BadMagic
        );
        let mut c = b.clone();
        c[8] = 9;
        assert_eq!(
            Checkpoint::from_bytes(&c).unwrap_err(),
            CheckpointError::Version(9)
        );
        let mut c = b.clone();
        let mid = c.len() / 2;
        c[mid] ^= 1;
        assert_eq!(
            Checkpoint::from_bytes(&c).unwrap_err(),
            CheckpointError::Checksum
        );
        assert_eq!(
            Checkpoint::from_bytes(b"hello world, this is not a checkpoint").unwrap_err(),
            CheckpointError::BadMagic
        );
    }

    #[test]
    fn a_network_that_does_not_fit_its_config_is_an_error() {
        let mut c = sample();
        c.network = QNetwork::new(&[65, 32, 4], &mut crate::rng::stream(1, 2)).into();
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert_eq!(
            e,
            CheckpointError::Shape {
                expected: vec![65, 64, 4],
                found: vec![65, 32, 4]
            }
        );
        // valid checksum around a config that does not parse
        let mut b = sample().to_bytes();
        assert_eq!(b[HEADER + 16], b'{');
        b[HEADER + 16] = b'[';
        let end = b.len() - 8;
        let sum = fnv1a(&b[..end]);
        b[end..].copy_from_slice(&sum.to_le_bytes());
        let e = Checkpoint::from_bytes(&b).unwrap_err();
        assert!(matches!(e, CheckpointError::Config(_)), "{e:?}");
        // the config's history changes the input size
        let mut c = sample();
        c.config.history = crate::History::Last(2);
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert!(matches!(e, CheckpointError::Shape { .. }), "{e:?}");
        // an MLP under a recurrent config, and the other way round
        let mut c = recurrent_sample();
        c.network = sample().network;
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert_eq!(
            e,
            CheckpointError::Kind {
                expected: 1,
                found: 0
            }
        );
        let mut c = sample();
        c.network = recurrent_sample().network;
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert_eq!(
            e,
            CheckpointError::Kind {
                expected: 0,
                found: 1
            }
        );
        // a GRU of other units than its config's
        let mut c = recurrent_sample();
        c.network = GruNetwork::new(65, 32, &mut crate::rng::stream(1, 2)).into();
        let e = Checkpoint::from_bytes(&c.to_bytes()).unwrap_err();
        assert_eq!(
            e,
            CheckpointError::Shape {
                expected: vec![65, 64, 4],
                found: vec![65, 32, 4]
            }
        );
        // version 2 (development branches only) is refused as such
        let mut b = sample().to_bytes();
        b[8..12].copy_from_slice(&2u32.to_le_bytes());
        assert_eq!(
            Checkpoint::from_bytes(&b).unwrap_err(),
            CheckpointError::Version(2)
        );
    }
}
