//! Snapshot tests of generated worlds and test sets. Each world snapshot holds the
//! spec, the sha256 of the PNG bytes and the ASCII rendering; a change of either
//! the pixels or the PNG encoding shows up here for review.

use worldgen::{Kind, Layout, TestSet, WorldParams, WorldSpec};

fn world_snapshot(spec: &WorldSpec) -> String {
    let world = spec.generate();
    let layout = Layout::from_world(&world).expect("generated worlds are lines");
    let corners: Vec<String> = layout
        .corners
        .iter()
        .map(|&i| format!("({}, {})", layout.chain[i].x, layout.chain[i].y))
        .collect();
    format!(
        "{}\nsha256 {}\npath {} cells, corners at {}\n{}",
        spec.label(),
        world.sha256(),
        layout.chain.len(),
        corners.join(" "),
        world.to_ascii()
    )
}

fn check_kind(kind: Kind, params: WorldParams, seeds: &[u64], tag: &str) {
    for &seed in seeds {
        let spec = WorldSpec::new(kind, seed, &params).unwrap();
        insta::assert_snapshot!(format!("{tag}_{seed}"), world_snapshot(&spec));
    }
}

#[test]
fn static_world_is_the_same_for_every_seed() {
    check_kind(Kind::Static, WorldParams::default(), &[0], "static");
    let a = WorldSpec::new(Kind::Static, 0, &WorldParams::default()).unwrap();
    let b = WorldSpec::new(Kind::Static, 12345, &WorldParams::default()).unwrap();
    assert_eq!(a.generate().to_png(), b.generate().to_png());
    let line = WorldParams {
        target: worldgen::TargetShape::Line,
        ..WorldParams::default()
    };
    check_kind(Kind::Static, line, &[0], "static_line");
}

#[test]
fn one_corner_worlds() {
    check_kind(
        Kind::OneCorner,
        WorldParams::default(),
        &[0, 1, 7],
        "one_corner",
    );
}

#[test]
fn rotated_worlds() {
    check_kind(Kind::Rotated, WorldParams::default(), &[0, 1, 7], "rotated");
}

#[test]
fn rotated_any_angle_worlds() {
    let p = WorldParams {
        any_angle: true,
        ..WorldParams::default()
    };
    check_kind(Kind::Rotated, p, &[0, 1, 7], "rotated_any_angle");
}

#[test]
fn multi_corner_worlds() {
    check_kind(
        Kind::MultiCorner,
        WorldParams::default(),
        &[0, 1, 7, 42],
        "multi_corner",
    );
    let p = WorldParams {
        size: (100, 60),
        corners: Some(worldgen::CornerRange { min: 8, max: 12 }),
        ..WorldParams::default()
    };
    check_kind(Kind::MultiCorner, p, &[3], "multi_corner_100x60_8_12");
}

#[test]
fn multi_corner_worlds_of_the_code_generator() {
    let p = WorldParams {
        generator: worldgen::Generator::Code,
        ..WorldParams::default()
    };
    check_kind(Kind::MultiCorner, p, &[0, 1, 7], "multi_corner_code");
}

fn set_summary(set: &TestSet) -> String {
    let mut s = format!(
        "{}: {}\n{} worlds, {} starts, mean distance {:.3}\nset sha256 {}\n",
        set.name,
        set.description,
        set.worlds.len(),
        set.starts.len(),
        set.mean_distance(),
        worldgen::sha256_hex(set.to_json().as_bytes())
    );
    for st in &set.starts {
        s += &format!(
            "w{} ({}, {}) d={} c={}\n",
            st.world, st.x, st.y, st.distance, st.corners
        );
    }
    s
}

#[test]
fn behaviour_test_sets() {
    let size = worldgen::testset::GeneratedSize {
        worlds: 3,
        starts: 4,
        first: 0,
    };
    for name in worldgen::testset::BUILTIN {
        let set = TestSet::builtin(name, size, &WorldParams::default()).unwrap();
        insta::assert_snapshot!(format!("set_{name}"), set_summary(&set));
    }
}
