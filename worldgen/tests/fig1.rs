//! The `static` world is Fig. 1 of the report pixel for pixel (gray levels
//! included), compared with the checked-in copy of the figure and, when the
//! shared reference folder is present, with the shared file too.

use std::path::PathBuf;
use worldgen::{Cell, World, WorldSpec};

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("worldgen sits in the workspace")
        .to_path_buf()
}

/// The 8-bit gray values of a PNG file, row-major, with its size.
fn gray_pixels(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let img = image::load_from_memory(bytes).expect("a PNG").to_luma8();
    (img.width(), img.height(), img.into_raw())
}

fn check_against_figure(file: &PathBuf) {
    let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let want = gray_pixels(&bytes);
    let world = WorldSpec::static_world().generate();
    let got = gray_pixels(&world.to_png());
    assert_eq!((got.0, got.1), (want.0, want.1), "size");
    let diff: Vec<(usize, usize, u8, u8)> = (0..want.2.len())
        .filter(|&i| got.2[i] != want.2[i])
        .map(|i| (i % 70, i / 70, got.2[i], want.2[i]))
        .collect();
    assert!(
        diff.is_empty(),
        "{} pixels differ from {} (x, y, ours, figure): {:?}",
        diff.len(),
        file.display(),
        &diff[..diff.len().min(10)]
    );
    // read as a world, the figure is the static world, its path level kept
    let read = World::from_png(&bytes, Some((70, 70))).unwrap();
    assert_eq!(read, world);
    assert_eq!(read.path_level(), 150);
}

#[test]
fn static_world_is_the_checked_in_copy_of_fig1() {
    check_against_figure(&workspace_root().join("datasets/reference/fig1-static-world.png"));
}

#[test]
fn static_world_is_the_shared_fig1_when_present() {
    let shared = workspace_root().join("../shared/reference/report-figures/fig1-static-world.png");
    if shared.exists() {
        check_against_figure(&shared);
    } else {
        eprintln!("{} is absent; checked the copy only", shared.display());
    }
}

#[test]
fn static_world_has_the_geometry_of_fig1() {
    let w = WorldSpec::static_world().generate();
    let at = |x, y| w.get(glam::IVec2::new(x, y));
    let targets = [(15, 36), (14, 37), (15, 37), (16, 37), (15, 38)];
    for x in 0..70 {
        for y in 0..70 {
            let want = if targets.contains(&(x, y)) {
                Cell::Target
            } else if (x == 15 && (18..=53).contains(&y)) || (y == 18 && (15..=39).contains(&x)) {
                Cell::Path
            } else {
                Cell::Background
            };
            assert_eq!(at(x, y), want, "({x}, {y})");
        }
    }
    let count = |c| w.cells().iter().filter(|&&k| k == c).count();
    assert_eq!((count(Cell::Path), count(Cell::Target)), (57, 5));
}

/// The starts of a built-in set on Fig. 1, row-major.
fn starts_of(name: &str) -> Vec<glam::IVec2> {
    let set = worldgen::TestSet::builtin(
        name,
        worldgen::testset::GeneratedSize::default(),
        &worldgen::WorldParams::default(),
    )
    .unwrap();
    assert_eq!(set.worlds.len(), 1);
    assert_eq!(
        set.worlds[0].sha256,
        WorldSpec::static_world().generate().sha256()
    );
    set.starts.iter().map(|s| s.point()).collect()
}

#[test]
fn standard_starts_follow_the_code_training_rule() {
    let w = WorldSpec::static_world().generate();
    let s = starts_of("standard");
    assert_eq!(s.len(), 33);
    for p in &s {
        assert!((15..=54).contains(&p.x) && (15..=54).contains(&p.y), "{p}");
        assert!(worldgen::is_valid_start(&w, *p, 7), "{p}");
    }
    let mut distinct = s.clone();
    distinct.dedup();
    assert_eq!(distinct.len(), 33, "distinct and sorted");
    assert_eq!(s, starts_of("standard"), "a fixed stream");
}

#[test]
fn above_and_below_are_the_areas_of_fig6_restricted_to_valid_starts() {
    let w = WorldSpec::static_world().generate();
    let area = |x0: i32, x1: i32, y0: i32, y1: i32| -> Vec<glam::IVec2> {
        worldgen::valid_starts(&w, 7)
            .into_iter()
            .filter(|p| (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y))
            .collect()
    };
    assert_eq!(starts_of("above"), area(12, 18, 14, 36));
    assert_eq!(starts_of("below"), area(12, 18, 37, 56));
    // the target's view excludes the rows around it: none of y 33..41
    assert!(starts_of("above").iter().all(|p| p.y <= 32));
    assert!(starts_of("below").iter().all(|p| p.y >= 42));
}

#[test]
fn corner_starts_are_those_whose_route_turns_the_corner() {
    let set = worldgen::TestSet::builtin(
        "corner",
        worldgen::testset::GeneratedSize::default(),
        &worldgen::WorldParams::default(),
    )
    .unwrap();
    assert!(set.starts.iter().all(|s| s.corners == 1));
    let w = WorldSpec::static_world().generate();
    let l = worldgen::Layout::from_world(&w).unwrap();
    let all = worldgen::valid_starts(&w, 7);
    let want: Vec<glam::IVec2> = all
        .into_iter()
        .filter(|&p| l.corners_on_route(l.nearest_index(p)) == 1)
        .collect();
    assert_eq!(
        set.starts.iter().map(|s| s.point()).collect::<Vec<_>>(),
        want
    );
    // the far end of the horizontal leg is a corner start, the bottom of the
    // vertical leg is not
    assert!(want.contains(&glam::IVec2::new(39, 20)));
    assert!(!want.contains(&glam::IVec2::new(15, 50)));
}

/// The target-shape arm of the ablation trains on Fig. 1 with a line target and
/// is scored on the static sets of that world: they must be the same starts as
/// Fig. 1's, on the other world, so that only the target differs.
#[test]
fn static_sets_with_a_line_target_have_fig1_starts_on_the_line_world() {
    let line = WorldSpec::static_with(worldgen::TargetShape::Line);
    let world = line.generate();
    assert_eq!(world.targets().len(), 3);
    assert_ne!(
        world.sha256(),
        WorldSpec::static_world().generate().sha256()
    );
    for name in ["standard", "corner", "above", "below"] {
        let params = worldgen::WorldParams {
            target: worldgen::TargetShape::Line,
            ..worldgen::WorldParams::default()
        };
        let set =
            worldgen::TestSet::builtin(name, worldgen::testset::GeneratedSize::default(), &params)
                .unwrap();
        assert_eq!(set.worlds.len(), 1, "{name}");
        assert_eq!(set.worlds[0].sha256, world.sha256(), "{name}");
        let starts: Vec<glam::IVec2> = set.starts.iter().map(|s| s.point()).collect();
        assert_eq!(starts, starts_of(name), "{name}");
        assert!(starts
            .iter()
            .all(|p| worldgen::is_valid_start(&world, *p, 7)));
    }
}
