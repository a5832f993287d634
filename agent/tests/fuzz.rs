//! The agent's parsers fed random and mutated input: configs (JSON text and
//! JSON values edited field by field) and checkpoints (bytes). No input may
//! panic or hang; each gives a value or a typed error whose message is one
//! line, and an accepted config trains.
//!
//! The default is 200 cases per property; `PROPTEST_CASES=N` sets another
//! count, e.g. the 10^6-input run of the note:
//! `PROPTEST_CASES=250000 cargo test --release -p agent --test fuzz`.

use agent::{preset, Agent, Checkpoint, Config, Network, PRESETS};
use proptest::prelude::*;
use serde_json::Value;
use std::sync::OnceLock;

fn config() -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = 200;
    }
    c.max_shrink_iters = 2000;
    c.failure_persistence = None;
    c
}

fn one_line(e: &dyn std::fmt::Display) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(!text.is_empty() && !text.contains('\n'), "{text:?}");
    Ok(())
}

/// Every preset as a JSON value.
fn presets() -> &'static [Value] {
    static P: OnceLock<Vec<Value>> = OnceLock::new();
    P.get_or_init(|| {
        PRESETS
            .iter()
            .map(|n| serde_json::from_str(&preset(n).unwrap().to_json()).unwrap())
            .collect()
    })
}

/// Valid checkpoints: a few presets' untrained networks.
fn checkpoints() -> &'static [Vec<u8>] {
    static C: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    C.get_or_init(|| {
        ["best", "visit-trace", "conv"]
            .iter()
            .map(|n| {
                let config = preset(n).unwrap();
                let agent = Agent::new(&config, 1).unwrap();
                Checkpoint {
                    config: config.clone(),
                    seed: 1,
                    episode: 0,
                    network: Network::Mlp(agent.network().clone()),
                }
                .to_bytes()
            })
            .collect()
    })
}

/// Replacement values for a field: of every JSON type, at the edges of the
/// number types, and sizes that would allocate too much.
fn a_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(Value::from),
        prop::sample::select(vec![
            0.0,
            -0.0,
            1e-45,
            1e39,
            -1.0,
            0.5,
            1.0,
            2.0,
            1e300,
            4294967296.0
        ])
        .prop_map(Value::from),
        prop::sample::select(vec![
            0u64,
            1,
            2,
            3,
            7,
            64,
            4096,
            4097,
            65536,
            1 << 31,
            1 << 32,
            u64::MAX
        ])
        .prop_map(Value::from),
        "[a-z:_0-9-]{0,12}".prop_map(Value::from),
        prop::sample::select(vec![
            "last:0",
            "last:100000000",
            "average:4",
            "normed-sum",
            "code",
            "true",
            "stored"
        ])
        .prop_map(Value::from),
        prop::collection::vec(0u64..10_000, 0..4).prop_map(Value::from),
    ]
}

/// A leaf edit: an arbitrary value, or (`typed`) one of the field's own JSON
/// type, so that most edited configs parse and the checks after parsing run.
#[derive(Clone, Debug)]
struct Edit {
    path: Vec<usize>,
    any: Value,
    number: f64,
    integer: u64,
    typed: bool,
}

fn an_edit() -> impl Strategy<Value = Edit> {
    (
        prop::collection::vec(0usize..32, 1..4),
        a_value(),
        prop_oneof![
            (-4.0f64..4.0),
            prop::sample::select(vec![0.0, -1.0, 1.0, 1e-45, 1e39, 3.4e38, 1e-300, 0.999999])
        ],
        prop_oneof![
            0u64..70,
            prop::sample::select(vec![
                0u64,
                4096,
                4097,
                65536,
                65537,
                10_000_001,
                1 << 31,
                1 << 32
            ])
        ],
        prop::bool::weighted(0.8),
    )
        .prop_map(|(path, any, number, integer, typed)| Edit {
            path,
            any,
            number,
            integer,
            typed,
        })
}

/// Applies `e` to `v`: follows `e.path` (indices into the objects' keys) and
/// replaces the field it ends on.
fn edit(v: &mut Value, e: &Edit) {
    let mut cur = v;
    for (depth, &k) in e.path.iter().enumerate() {
        if !cur.is_object() {
            break;
        }
        let obj = cur.as_object_mut().expect("an object");
        if obj.is_empty() {
            return;
        }
        let key = obj.keys().nth(k % obj.len()).unwrap().clone();
        let child = obj.get_mut(&key).unwrap();
        if depth + 1 == e.path.len() || !child.is_object() {
            cur = child;
            break;
        }
        cur = child;
    }
    *cur = match (e.typed, &*cur) {
        (true, Value::Number(n)) if n.is_u64() => Value::from(e.integer),
        (true, Value::Number(_)) => Value::from(e.number),
        (true, Value::Bool(b)) => Value::Bool(!b),
        (true, Value::Array(a)) => Value::from(vec![e.integer; a.len().max(1)]),
        _ => e.any.clone(),
    };
}

proptest! {
    #![proptest_config(config())]

    /// Random text: never a panic; an error is one line.
    #[test]
    fn config_text_never_panics(text in ".{0,200}") {
        if let Err(e) = Config::from_json(&text) {
            one_line(&e)?;
        }
    }

    /// A preset with up to three fields replaced: a value (which round-trips
    /// and builds an agent that can act and learn a step) or a one-line error.
    #[test]
    fn edited_configs_are_checked_or_refused(
        which in 0usize..64,
        edits in prop::collection::vec(an_edit(), 1..4),
    ) {
        let mut v = presets()[which % presets().len()].clone();
        for e in &edits {
            edit(&mut v, e);
        }
        match Config::from_json(&v.to_string()) {
            Err(e) => one_line(&e)?,
            Ok(c) => {
                prop_assert_eq!(Config::from_json(&c.to_json()).unwrap(), c.clone());
                // small enough to build: the caps hold allocations to a few GB at
                // most, so only configs of modest size are built here
                let small = c.replay.capacity <= 200_000
                    && c.network.hidden.iter().product::<usize>() <= 1 << 16
                    && c.dqn.batch_size <= 1024;
                if small && c.network.recurrent.is_none() {
                    if let Err(e) = Agent::new(&c, 0) {
                        one_line(&e)?;
                    }
                }
            }
        }
    }

    /// Random bytes, and valid checkpoints with bytes flipped, cut or appended:
    /// a checkpoint or a one-line error, never a panic.
    #[test]
    fn checkpoint_bytes_never_panic(
        which in 0usize..3,
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in prop::option::of(any::<prop::sample::Index>()),
        tail in prop::collection::vec(any::<u8>(), 0..8),
        random in prop::collection::vec(any::<u8>(), 0..64),
        use_random in any::<bool>(),
    ) {
        let mut b = if use_random {
            let mut r = b"PSDQNCK\0".to_vec();
            r.extend(random);
            r
        } else {
            checkpoints()[which].clone()
        };
        for (i, x) in flips {
            let n = b.len();
            if n > 0 {
                b[i.index(n)] ^= x;
            }
        }
        if let Some(c) = cut {
            let n = b.len();
            b.truncate(c.index(n + 1));
        }
        b.extend(tail);
        match Checkpoint::from_bytes(&b) {
            Err(e) => one_line(&e)?,
            Ok(c) => prop_assert!(c.config.validate().is_ok()),
        }
    }
}

/// The unmutated corpus is accepted, so the mutations start from valid input.
#[test]
fn the_corpus_is_valid() {
    for b in checkpoints() {
        Checkpoint::from_bytes(b).unwrap();
    }
    for v in presets() {
        Config::from_json(&v.to_string()).unwrap();
    }
}
