//! Worlds drawn by hand: any one path level loads and round-trips, stray levels
//! are named, and target blobs (plus, 3 x 3 square) end the route instead of
//! branching it.

use glam::IVec2;
use worldgen::{
    distances_to_target, Cell, Kind, Layout, LayoutError, TargetShape, World, WorldError,
    WorldParams, WorldSpec,
};

/// A 70 x 70 world from a function of (x, y) giving a gray level, as a PNG.
fn png(f: impl Fn(u32, u32) -> u8) -> Vec<u8> {
    let img = image::GrayImage::from_fn(70, 70, |x, y| image::Luma([f(x, y)]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// A horizontal path at row 20 from x = 10 to 50 at `level`, with a target blob
/// given by `target`.
fn line_world(level: u8, target: impl Fn(u32, u32) -> bool) -> Vec<u8> {
    png(|x, y| {
        if target(x, y) {
            255
        } else if y == 20 && (10..=50).contains(&x) {
            level
        } else {
            0
        }
    })
}

fn plus_at(cx: u32, cy: u32) -> impl Fn(u32, u32) -> bool {
    move |x, y| x.abs_diff(cx) + y.abs_diff(cy) <= 1
}

#[test]
fn any_single_path_level_loads_and_round_trips() {
    for level in [1u8, 100, 128, 150, 254] {
        let bytes = line_world(level, plus_at(30, 20));
        let w = World::from_png(&bytes, Some((70, 70))).unwrap();
        assert_eq!(w.path_level(), level);
        assert_eq!(w.level(IVec2::new(12, 20)), level);
        assert_eq!(w.level(IVec2::new(30, 21)), 255);
        assert_eq!(w.max_level(), 255);
        let again = World::from_png(&w.to_png(), Some((70, 70))).unwrap();
        assert_eq!(again, w);
        let img = image::load_from_memory(&w.to_png()).unwrap().to_luma8();
        let orig = image::load_from_memory(&bytes).unwrap().to_luma8();
        assert_eq!(img.into_raw(), orig.into_raw(), "level {level}");
    }
}

#[test]
fn two_path_levels_are_refused_naming_both() {
    let bytes = png(|x, y| match (x, y) {
        (30, 20) => 255,
        (10..=25, 20) => 150,
        (26..=29, 20) => 128,
        _ => 0,
    });
    let e = World::from_png(&bytes, None).unwrap_err();
    assert_eq!(
        e,
        WorldError::StrayLevel {
            x: 26,
            y: 20,
            level: 128,
            path_level: 150,
            count: 4
        }
    );
    let text = e.to_string();
    assert!(!text.contains('\n'), "{text}");
    assert!(
        text.starts_with(
            "stray gray level 128 at pixel (26, 20) (4 such pixels): the path is already level 150"
        ),
        "{text}"
    );
    assert_eq!(
        World::blank(8, 8).unwrap().with_path_level(255),
        Err(WorldError::BadPathLevel(255))
    );
}

/// The chain of a drawn world: its length, the target indices, and its ends.
fn check_layout(bytes: &[u8], len: usize, targets: &[usize], ends: (IVec2, IVec2)) {
    let w = World::from_png(bytes, None).unwrap();
    let l = Layout::from_world(&w).unwrap();
    assert_eq!(l.chain.len(), len);
    assert_eq!(l.targets, targets);
    assert_eq!((l.chain[0], *l.chain.last().unwrap()), ends);
    assert!(l.corners.is_empty(), "{:?}", l.corners);
    for pair in l.chain.windows(2) {
        assert_eq!(worldgen::geom::manhattan(pair[0], pair[1]), 1, "{pair:?}");
    }
}

#[test]
fn a_target_blob_on_the_path_is_part_of_the_route_not_a_branch() {
    let (a, b) = (IVec2::new(10, 20), IVec2::new(50, 20));
    // a plus in the middle of the path: the route crosses it by its 3 path pixels
    check_layout(&line_world(150, plus_at(30, 20)), 41, &[19, 20, 21], (a, b));
    // a plus ending the path: the blob comes before (10, 20) in row order, so
    // the chain starts in it, at its pixel farthest from the path that keeps the
    // line straight, (53, 20)
    check_layout(
        &line_world(150, plus_at(52, 20)),
        44,
        &[0, 1, 2],
        (IVec2::new(53, 20), a),
    );
    // a 3 x 3 square in the middle and at the end
    let square = |cx: u32| move |x: u32, y: u32| x.abs_diff(cx) <= 1 && y.abs_diff(20) <= 1;
    check_layout(&line_world(150, square(30)), 41, &[19, 20, 21], (a, b));
    // a square ending it: a farthest pixel is a corner of the square, (53, 19)
    // the first in row order
    check_layout(
        &line_world(150, square(52)),
        45,
        &[0, 1, 2, 3],
        (IVec2::new(53, 19), a),
    );
}

#[test]
fn a_path_touching_the_blob_from_three_sides_branches() {
    let bytes = png(|x, y| match (x, y) {
        _ if x.abs_diff(30) + y.abs_diff(20) <= 1 => 255,
        (10..=50, 20) => 150,
        (30, 22..=40) => 150,
        _ => 0,
    });
    let w = World::from_png(&bytes, None).unwrap();
    assert_eq!(
        Layout::from_world(&w),
        Err(LayoutError::Branch { x: 30, y: 19 })
    );
}

#[test]
fn every_kind_has_the_plus_by_default_and_the_line_on_request() {
    for kind in Kind::ALL {
        for seed in [0, 1, 2, 3] {
            for (shape, pixels) in [(TargetShape::Plus, 5), (TargetShape::Line, 3)] {
                let p = WorldParams {
                    target: shape,
                    ..WorldParams::default()
                };
                let spec = WorldSpec::new(kind, seed, &p).unwrap();
                let w = spec.generate();
                let t = w.targets();
                assert_eq!(t.len(), pixels, "{}", spec.label());
                if shape == TargetShape::Plus {
                    let centre = t[2];
                    assert!(t.iter().all(|&q| worldgen::geom::manhattan(q, centre) <= 1));
                    assert_eq!(w.path_level(), Cell::PATH_LEVEL);
                }
                let l = Layout::from_world(&w).unwrap();
                assert_eq!(l.targets.len(), 3, "{}", spec.label());
                // distances are 0 on every target pixel, blob arms included
                let d = distances_to_target(&w);
                assert!(t.iter().all(|&q| d[w.index(q)] == 0));
            }
        }
    }
    let line = WorldParams {
        target: TargetShape::Line,
        ..WorldParams::default()
    };
    let spec = WorldSpec::new(Kind::Static, 0, &line).unwrap();
    assert_eq!(spec.label(), "static/seed=0/70x70/target=line");
    assert_eq!(
        spec.generate().targets(),
        [IVec2::new(15, 36), IVec2::new(15, 37), IVec2::new(15, 38)]
    );
    let json = serde_json::to_string(&spec).unwrap();
    assert!(json.contains(r#""target":"line""#), "{json}");
    let plain = serde_json::to_string(&WorldSpec::static_world()).unwrap();
    assert!(!plain.contains("target"), "{plain}");
}

/// A spec read from JSON is checked as `WorldSpec::new` checks it.
fn check_spec_json(json: &str, expected: Result<WorldSpec, &str>) {
    let got = serde_json::from_str::<WorldSpec>(json);
    match (got, expected) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "{json}"),
        (Err(e), Err(needle)) => assert!(e.to_string().contains(needle), "{json}: {e}"),
        (got, want) => panic!("{json}: got {got:?}, want {want:?}"),
    }
}

#[test]
fn specs_read_from_files_are_checked() {
    let code = WorldParams {
        generator: worldgen::Generator::Code,
        ..WorldParams::default()
    };
    check_spec_json(
        r#"{"kind": "static", "seed": 0, "width": 70, "height": 70}"#,
        Ok(WorldSpec::static_world()),
    );
    check_spec_json(
        r#"{"kind": "multi-corner", "seed": 3, "width": 70, "height": 70, "generator": "code"}"#,
        Ok(WorldSpec::new(Kind::MultiCorner, 3, &code).unwrap()),
    );
    check_spec_json(
        r#"{"kind": "multi-corner", "seed": 3, "width": 20, "height": 20, "generator": "code"}"#,
        Err("width and height must be 40..=4096"),
    );
    check_spec_json(
        r#"{"kind": "static", "seed": 0, "width": 70, "height": 70, "generator": "code"}"#,
        Err("option --generator does not apply to kind static"),
    );
    check_spec_json(
        r#"{"kind": "multi-corner", "seed": 0, "width": 70, "height": 70, "corners": {"min": 5, "max": 2}}"#,
        Err("MIN is larger than MAX"),
    );
    check_spec_json(
        r#"{"kind": "static", "seed": 0, "width": 60, "height": 70}"#,
        Err("leave out --size"),
    );
    check_spec_json(
        r#"{"kind": "static", "seed": 0, "width": 70, "height": 70, "target": "ring"}"#,
        Err("unknown variant `ring`"),
    );
    // every stored spec round-trips
    for kind in Kind::ALL {
        let spec = WorldSpec::new(kind, 5, &WorldParams::default()).unwrap();
        let back: WorldSpec = serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
    }
}
