//! Every parser of worldgen fed random and mutated input: PNG worlds, test-set
//! JSON (parsed, then loaded), world-spec JSON (parsed, then generated). No
//! input may panic or hang; each gives a value or a typed error whose message
//! is one line.
//!
//! The default is 200 cases per property (a few seconds); `PROPTEST_CASES=N`
//! sets another count, for example a run of more than 10^6 inputs:
//! `PROPTEST_CASES=200000 cargo test --release -p worldgen --test fuzz`.

use proptest::prelude::*;
use serde_json::Value;
use std::path::Path;
use std::sync::OnceLock;
use worldgen::testset::{GeneratedSize, WorldRef, WorldSource};
use worldgen::{Kind, TestSet, World, WorldParams, WorldSpec};

fn config() -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = 200;
    }
    c.max_shrink_iters = 2000;
    c.failure_persistence = None;
    c
}

/// An error message must be one non-empty line.
fn one_line(e: &dyn std::fmt::Display) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(!text.is_empty() && !text.contains('\n'), "{text:?}");
    Ok(())
}

// ---------------------------------------------------------------- PNG worlds

/// Valid world PNGs: generated worlds (gray) and the same as RGBA and gray +
/// alpha, so every decoder path is mutated.
fn png_corpus() -> &'static [Vec<u8>] {
    static CORPUS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let p = WorldParams::default();
        let worlds: Vec<World> = [
            WorldSpec::static_world(),
            WorldSpec::new(Kind::OneCorner, 1, &p).unwrap(),
            WorldSpec::new(Kind::MultiCorner, 2, &p).unwrap(),
            WorldSpec::new(
                Kind::OneCorner,
                3,
                &WorldParams {
                    size: (17, 24),
                    ..p.clone()
                },
            )
            .unwrap(),
        ]
        .iter()
        .map(WorldSpec::generate)
        .collect();
        let mut out: Vec<Vec<u8>> = worlds.iter().map(World::to_png).collect();
        let w = &worlds[0];
        let levels = |x: u32, y: u32| w.level(glam::IVec2::new(x as i32, y as i32));
        let rgba = image::RgbaImage::from_fn(w.width(), w.height(), |x, y| {
            let l = levels(x, y);
            image::Rgba([l, l, l, 255])
        });
        let la = image::GrayAlphaImage::from_fn(w.width(), w.height(), |x, y| {
            image::LumaA([levels(x, y), 255])
        });
        for img in [
            image::DynamicImage::ImageRgba8(rgba),
            image::DynamicImage::ImageLumaA8(la),
        ] {
            let mut c = std::io::Cursor::new(Vec::new());
            img.write_to(&mut c, image::ImageFormat::Png).unwrap();
            out.push(c.into_inner());
        }
        out
    })
}

/// The chunks of a PNG: (offset of the length field, data length).
fn chunks(png: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 12 <= png.len() {
        let len = u32::from_be_bytes(png[at..at + 4].try_into().unwrap()) as usize;
        if at + 12 + len > png.len() {
            break;
        }
        out.push((at, len));
        at += 12 + len;
    }
    out
}

/// Recomputes every chunk's CRC, so that a mutation reaches the decoder
/// instead of stopping at the checksum.
fn fix_crcs(png: &mut [u8]) {
    for (at, len) in chunks(png) {
        let crc = crc32fast::hash(&png[at + 4..at + 8 + len]);
        png[at + 8 + len..at + 12 + len].copy_from_slice(&crc.to_be_bytes());
    }
}

#[derive(Clone, Debug)]
enum PngEdit {
    /// Set byte `pos % len` to `value`.
    Set(usize, u8),
    /// Cut the file at `pos % len`.
    Cut(usize),
    /// Insert `value` at `pos % len`.
    Insert(usize, u8),
    /// Write width and height into IHDR.
    Size(u32, u32),
}

fn png_edit() -> impl Strategy<Value = PngEdit> {
    let side = prop_oneof![
        Just(0u32),
        Just(7),
        Just(8),
        Just(70),
        Just(4096),
        Just(4097),
        Just(100_000),
        Just(u32::MAX),
        any::<u32>(),
    ];
    prop_oneof![
        4 => (any::<usize>(), any::<u8>()).prop_map(|(p, v)| PngEdit::Set(p, v)),
        1 => any::<usize>().prop_map(PngEdit::Cut),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(p, v)| PngEdit::Insert(p, v)),
        1 => (side.clone(), side).prop_map(|(w, h)| PngEdit::Size(w, h)),
    ]
}

fn apply(mut png: Vec<u8>, edits: &[PngEdit], fix: bool) -> Vec<u8> {
    for e in edits {
        if png.is_empty() {
            break;
        }
        let n = png.len();
        match *e {
            PngEdit::Set(p, v) => png[p % n] = v,
            PngEdit::Cut(p) => png.truncate(p % n),
            PngEdit::Insert(p, v) => png.insert(p % n, v),
            PngEdit::Size(w, h) => {
                // IHDR data starts at byte 16
                if n >= 24 {
                    png[16..20].copy_from_slice(&w.to_be_bytes());
                    png[20..24].copy_from_slice(&h.to_be_bytes());
                }
            }
        }
    }
    if fix {
        fix_crcs(&mut png);
    }
    png
}

fn check_png(bytes: &[u8]) -> Result<(), TestCaseError> {
    match World::from_png(bytes, None) {
        Ok(world) => {
            // a world that loads is a valid world and round-trips
            prop_assert!(world.validate().is_ok());
            prop_assert_eq!(World::from_png(&world.to_png(), None).unwrap(), world);
        }
        Err(e) => one_line(&e)?,
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn png_of_random_bytes(
        bytes in prop::collection::vec(any::<u8>(), 0..512),
        signed in any::<bool>(),
    ) {
        // half the cases start with the PNG signature, to get past it
        let mut b = if signed { b"\x89PNG\r\n\x1a\n".to_vec() } else { Vec::new() };
        b.extend(bytes);
        check_png(&b)?;
    }

    #[test]
    fn png_mutated_from_a_valid_world(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec(png_edit(), 0..6),
        fix in any::<bool>(),
    ) {
        let corpus = png_corpus();
        let png = apply(corpus[which.index(corpus.len())].clone(), &edits, fix);
        check_png(&png)?;
    }
}

// ------------------------------------------------------------- test-set JSON

/// Valid sets as JSON values: `standard`, a small generated multi-corner set,
/// and a set of one PNG file world (absolute path, in a temporary folder).
fn set_corpus() -> &'static [Value] {
    static CORPUS: OnceLock<Vec<Value>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let small = GeneratedSize {
            worlds: 2,
            starts: 3,
            first: 0,
        };
        let multi = TestSet::builtin("multi-corner", small, &WorldParams::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("worldgen-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = WorldSpec::new(Kind::OneCorner, 5, &WorldParams::default()).unwrap();
        let world = spec.generate();
        let file = dir.join("w.png");
        std::fs::write(&file, world.to_png()).unwrap();
        let from_file = TestSet::from_worlds(
            "file",
            "one file world",
            vec![(WorldSource::File(file.display().to_string()), world)],
            worldgen::testset::StartFilter::Corner,
            Some(4),
        )
        .unwrap();
        [TestSet::standard(), multi, from_file]
            .iter()
            .map(|s| serde_json::from_str(&s.to_json()).unwrap())
            .collect()
    })
}

/// Every JSON pointer into `v`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                pointers(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        prop_oneof![
            Just(0i64),
            Just(-1),
            Just(1),
            Just(2),
            Just(5),
            Just(6),
            Just(7),
            Just(8),
            Just(17),
            Just(40),
            Just(69),
            Just(70),
            Just(4097),
            Just(100_001),
            Just(i32::MAX as i64 + 1),
            Just(i64::MIN),
        ]
        .prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        Just(Value::from(u64::MAX)),
        Just(Value::from(1u64 << 63)),
        any::<f64>()
            .prop_map(|f| serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number)),
        "[a-z0-9-]{0,12}".prop_map(Value::String),
        prop_oneof![
            Just("static"),
            Just("one-corner"),
            Just("rotated"),
            Just("multi-corner"),
            Just("code"),
            Just("line"),
            Just("-"),
            Just("/dev/zero"),
            Just("../../etc/passwd"),
        ]
        .prop_map(|s| Value::String(s.into())),
        Just(Value::Array(vec![])),
        Just(Value::Object(Default::default())),
        Just(serde_json::json!({"min": 100001, "max": 100001})),
        Just(serde_json::json!({"min": 1, "max": 4000000000u64})),
    ]
}

#[derive(Clone, Debug)]
enum JsonEdit {
    /// Replace the value at pointer `i % n` by a leaf.
    Replace(usize, Value),
    /// Remove the member or element at pointer `i % n`.
    Remove(usize),
    /// Append a copy of the value at pointer `i % n` to its array, or add a
    /// member to its object.
    Grow(usize, String),
}

fn json_edit() -> impl Strategy<Value = JsonEdit> {
    prop_oneof![
        4 => (any::<usize>(), leaf()).prop_map(|(i, v)| JsonEdit::Replace(i, v)),
        1 => any::<usize>().prop_map(JsonEdit::Remove),
        1 => (any::<usize>(), "[a-z_]{1,8}").prop_map(|(i, k)| JsonEdit::Grow(i, k)),
    ]
}

fn edit_json(v: &mut Value, e: &JsonEdit) {
    let mut ps = Vec::new();
    pointers(v, String::new(), &mut ps);
    let pick = |i: usize| ps[i % ps.len()].clone();
    match e {
        JsonEdit::Replace(i, leaf) => {
            if let Some(x) = v.pointer_mut(&pick(*i)) {
                *x = leaf.clone();
            }
        }
        JsonEdit::Remove(i) => {
            let p = pick(*i);
            if let Some((parent, key)) = p.rsplit_once('/') {
                match v.pointer_mut(parent) {
                    Some(Value::Object(m)) => {
                        m.remove(key);
                    }
                    Some(Value::Array(a)) => {
                        if let Ok(k) = key.parse::<usize>() {
                            if k < a.len() {
                                a.remove(k);
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        JsonEdit::Grow(i, key) => match v.pointer_mut(&pick(*i)) {
            Some(Value::Array(a)) if !a.is_empty() => {
                let first = a[0].clone();
                a.push(first);
            }
            Some(Value::Object(m)) => {
                m.insert(key.clone(), Value::from(1));
            }
            _ => {}
        },
    }
}

/// Loading generates the worlds of a set: allowed only for small specs so a
/// mutated size of 4096 x 4096 does not make the run slow (parsing is fuzzed
/// for every size).
fn small_enough(set: &TestSet) -> bool {
    set.worlds.len() <= 4
        && set.worlds.iter().all(|w: &WorldRef| match &w.source {
            WorldSource::Spec(s) => s.size().0 * s.size().1 <= 120 * 120,
            WorldSource::File(_) => true,
        })
}

fn check_set_bytes(bytes: &[u8]) -> Result<(), TestCaseError> {
    match TestSet::from_json(bytes, "fuzz.json") {
        Ok(set) => {
            prop_assert!(!set.worlds.is_empty() && !set.starts.is_empty());
            // what serde gives is what from_json gives
            let via_serde: TestSet = serde_json::from_slice(bytes).unwrap();
            prop_assert_eq!(&via_serde, &set);
            if small_enough(&set) {
                match set.load_worlds(Path::new("/nonexistent")) {
                    Ok(worlds) => {
                        prop_assert_eq!(worlds.len(), set.worlds.len());
                        for st in &set.starts {
                            prop_assert!(worldgen::is_valid_start(
                                &worlds[st.world],
                                st.point(),
                                set.view
                            ));
                        }
                    }
                    Err(e) => one_line(&e)?,
                }
            }
        }
        Err(e) => {
            one_line(&e)?;
            // serde agrees that it is not a set
            prop_assert!(serde_json::from_slice::<TestSet>(bytes).is_err());
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn testset_of_random_text(text in "(\\PC|[{}\\[\\]\":,0-9])*") {
        check_set_bytes(text.as_bytes())?;
    }

    #[test]
    fn testset_mutated_from_a_valid_set(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec(json_edit(), 1..4),
    ) {
        let corpus = set_corpus();
        let mut v = corpus[which.index(corpus.len())].clone();
        for e in &edits {
            edit_json(&mut v, e);
        }
        check_set_bytes(serde_json::to_string(&v).unwrap().as_bytes())?;
    }

    #[test]
    fn testset_bytes_mutated_from_a_valid_set(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec(png_edit(), 1..4),
    ) {
        // byte-level edits of the JSON text (the PNG edits, without CRCs)
        let corpus = set_corpus();
        let text = serde_json::to_vec(&corpus[which.index(corpus.len())]).unwrap();
        check_set_bytes(&apply(text, &edits, false))?;
    }
}

// ------------------------------------------------------------ world-spec JSON

fn spec_value() -> impl Strategy<Value = Value> {
    let kind = prop_oneof![
        Just(Value::from("static")),
        Just(Value::from("one-corner")),
        Just(Value::from("rotated")),
        Just(Value::from("multi-corner")),
        leaf(),
    ];
    let side = prop_oneof![
        3 => Just(Value::from(70)),
        4 => (0u32..=130).prop_map(Value::from),
        1 => leaf(),
    ];
    let corners = prop_oneof![
        Just(None),
        (0u32..=25, 0u32..=30).prop_map(|(a, b)| Some(serde_json::json!({"min": a, "max": b}))),
        leaf().prop_map(Some),
    ];
    let opt = |s: BoxedStrategy<Value>| prop_oneof![Just(None), s.prop_map(Some)];
    (
        kind,
        prop_oneof![4 => any::<u64>().prop_map(Value::from), 1 => leaf()],
        side.clone(),
        side,
        corners,
        opt(prop_oneof![any::<bool>().prop_map(Value::Bool), leaf()].boxed()),
        opt(prop_oneof![Just(Value::from("plus")), Just(Value::from("line")), leaf()].boxed()),
        opt(prop_oneof![Just(Value::from("ours")), Just(Value::from("code")), leaf()].boxed()),
    )
        .prop_map(
            |(kind, seed, w, h, corners, any_angle, target, generator)| {
                let mut m = serde_json::Map::new();
                m.insert("kind".into(), kind);
                m.insert("seed".into(), seed);
                m.insert("width".into(), w);
                m.insert("height".into(), h);
                for (k, v) in [
                    ("corners", corners),
                    ("any_angle", any_angle),
                    ("target", target),
                    ("generator", generator),
                ] {
                    if let Some(v) = v {
                        m.insert(k.into(), v);
                    }
                }
                Value::Object(m)
            },
        )
}

fn check_spec_text(text: &str) -> Result<(), TestCaseError> {
    match serde_json::from_str::<WorldSpec>(text) {
        Ok(spec) => {
            // a spec that parses is one WorldSpec::new accepts, and generates
            let (w, h) = spec.size();
            let params = WorldParams {
                size: (w, h),
                corners: spec.corners(),
                any_angle: spec.any_angle(),
                target: spec.target(),
                generator: spec.generator(),
            };
            let again = WorldSpec::new(spec.kind(), spec.seed(), &params);
            prop_assert_eq!(again, Ok(spec.clone()));
            if w * h <= 130 * 130 {
                let world = spec.generate();
                prop_assert!(world.validate().is_ok());
                prop_assert_eq!(world.width(), w);
            }
        }
        // serde's own error type: it may quote a key or value holding a newline
        Err(e) => one_line(&worldgen::fsutil::one_line(&e.to_string()))?,
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn worldspec_of_random_objects(v in spec_value()) {
        check_spec_text(&v.to_string())?;
    }

    #[test]
    fn worldspec_of_random_text(text in "(\\PC|[{}\":,0-9])*") {
        check_spec_text(&text)?;
    }
}
