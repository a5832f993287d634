//! Properties of generation over many seeds and parameters.

use proptest::prelude::*;
use worldgen::geom::chebyshev;
use worldgen::testset::GeneratedSize;
use worldgen::{
    is_valid_start, CornerRange, Generator, Kind, Layout, TargetShape, TestSet, World, WorldParams,
    WorldSpec,
};

fn kind_and_params() -> impl Strategy<Value = (Kind, WorldParams)> {
    (kind_and_params_plus(), any::<bool>()).prop_map(|((kind, params), line)| {
        let target = if line {
            TargetShape::Line
        } else {
            TargetShape::Plus
        };
        (kind, WorldParams { target, ..params })
    })
}

fn kind_and_params_plus() -> impl Strategy<Value = (Kind, WorldParams)> {
    prop_oneof![
        Just((Kind::Static, WorldParams::default())),
        (20u32..=120, 20u32..=120).prop_map(|size| (
            Kind::OneCorner,
            WorldParams {
                size,
                ..WorldParams::default()
            }
        )),
        any::<bool>().prop_map(|any_angle| (
            Kind::Rotated,
            WorldParams {
                any_angle,
                ..WorldParams::default()
            }
        )),
        (24u32..=120, 24u32..=120, 1u32..=8, 0u32..=6).prop_map(|(w, h, min, extra)| (
            Kind::MultiCorner,
            WorldParams {
                size: (w, h),
                corners: Some(CornerRange {
                    min: min.min(worldgen::gen::max_corners(w, h)),
                    max: (min + extra).min(worldgen::gen::max_corners(w, h)),
                }),
                ..WorldParams::default()
            }
        )),
        (40u32..=120, 40u32..=120).prop_map(|size| (
            Kind::MultiCorner,
            WorldParams {
                size,
                generator: Generator::Code,
                ..WorldParams::default()
            }
        )),
    ]
}

/// Segment index of each chain cell: the number of corners before it.
fn segments(layout: &Layout) -> Vec<usize> {
    (0..layout.chain.len())
        .map(|i| layout.corners.iter().filter(|&&c| c < i).count())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_world_validates_and_is_a_line(seed in any::<u64>(), (kind, params) in kind_and_params()) {
        let spec = WorldSpec::new(kind, seed, &params).unwrap();
        let world = spec.generate();
        prop_assert_eq!(world.validate(), Ok(()));
        prop_assert_eq!((world.width(), world.height()), params.size);
        prop_assert_eq!(world.targets().len(), params.target.pixels());
        let layout = Layout::from_world(&world).unwrap();
        match kind {
            Kind::Static | Kind::OneCorner => prop_assert_eq!(layout.corners.len(), 1),
            Kind::Rotated => prop_assert_eq!(layout.corners.len(), 1, "{}", world.to_ascii()),
            Kind::MultiCorner if params.generator == Generator::Code => {
                // up to 5 segments; turns closer than the corner window merge
                prop_assert!(layout.corners.len() <= 4, "{}", world.to_ascii());
                prop_assert!(world.points().filter(|&p| world.get(p).is_on_path()).all(|p|
                    p.x >= 14 && p.y >= 14 && p.x <= params.size.0 as i32 - 14 && p.y <= params.size.1 as i32 - 14));
            }
            Kind::MultiCorner => {
                let c = params.corners.unwrap();
                let n = layout.corners.len() as u32;
                prop_assert!(c.min <= n && n <= c.max, "{} corners, asked {c}\n{}", n, world.to_ascii());
            }
        }
    }

    #[test]
    fn generation_is_deterministic_and_png_round_trips(seed in any::<u64>(), (kind, params) in kind_and_params()) {
        let spec = WorldSpec::new(kind, seed, &params).unwrap();
        let a = spec.generate().to_png();
        let b = spec.generate().to_png();
        prop_assert_eq!(&a, &b);
        let back = World::from_png(&a, Some(params.size)).unwrap();
        prop_assert_eq!(back.to_png(), a);
    }

    #[test]
    fn non_adjacent_segments_never_share_a_view(seed in any::<u64>(), w in 24u32..=100, h in 24u32..=100, min in 1u32..=6) {
        let most = worldgen::gen::max_corners(w, h);
        let params = WorldParams {
            size: (w, h),
            corners: Some(CornerRange { min: min.min(most), max: (min + 4).min(most) }),
            ..WorldParams::default()
        };
        let world = WorldSpec::new(Kind::MultiCorner, seed, &params).unwrap().generate();
        let layout = Layout::from_world(&world).unwrap();
        let seg = segments(&layout);
        for i in 0..layout.chain.len() {
            for j in i + 1..layout.chain.len() {
                if seg[j] >= seg[i] + 2 {
                    prop_assert!(
                        chebyshev(layout.chain[i], layout.chain[j]) >= worldgen::gen::GAP as u32,
                        "{} and {} of segments {} and {}\n{}",
                        layout.chain[i], layout.chain[j], seg[i], seg[j], world.to_ascii()
                    );
                }
            }
        }
    }

    #[test]
    fn every_start_of_a_generated_set_obeys_the_start_rule(first in 0u64..1_000_000, kind in prop_oneof![Just(Kind::OneCorner), Just(Kind::Rotated), Just(Kind::MultiCorner)], code in any::<bool>()) {
        let size = GeneratedSize { worlds: 3, starts: 5, first };
        let generator = if code && kind == Kind::MultiCorner { Generator::Code } else { Generator::Ours };
        let set = match TestSet::generated(kind, size, &WorldParams { generator, ..WorldParams::default() }) {
            Ok(set) => set,
            // the code's generator can draw three straight worlds in a row (seed
            // 2^63 + 418486 does): no start passes a corner, and the set is
            // refused with the typed error, never built empty
            Err(worldgen::testset::TestSetError::Empty { what, .. }) if code => {
                prop_assert_eq!(what, "start");
                return Ok(());
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        prop_assert_eq!(set.worlds.len(), 3);
        for st in &set.starts {
            let worldgen::testset::WorldSource::Spec(spec) = &set.worlds[st.world].source else { unreachable!() };
            prop_assert!(worldgen::testset::is_test_seed(spec.seed()));
            let world = spec.generate();
            prop_assert_eq!(&world.sha256(), &set.worlds[st.world].sha256);
            prop_assert!(is_valid_start(&world, st.point(), set.view));
            prop_assert!(st.corners >= 1);
            prop_assert_eq!(st.distance, worldgen::distances_to_target(&world)[world.index(st.point())]);
        }
    }
}

#[test]
fn every_start_of_the_static_sets_obeys_the_start_rule() {
    let world = WorldSpec::static_world().generate();
    for name in ["standard", "corner", "above", "below"] {
        let set =
            TestSet::builtin(name, GeneratedSize::default(), &WorldParams::default()).unwrap();
        assert!(!set.starts.is_empty(), "{name} is empty");
        for st in &set.starts {
            assert!(is_valid_start(&world, st.point(), 7), "{name}: {:?}", st);
            match name {
                "corner" => assert!(st.corners >= 1),
                "above" => assert!(
                    (12..=18).contains(&st.x) && (14..=36).contains(&st.y),
                    "{st:?}"
                ),
                "below" => assert!(
                    (12..=18).contains(&st.x) && (37..=56).contains(&st.y) && st.corners == 0,
                    "{st:?}"
                ),
                _ => {}
            }
        }
    }
}

#[test]
fn training_and_test_seed_ranges_are_disjoint() {
    assert!(!worldgen::testset::is_test_seed(
        worldgen::TEST_SEED_BASE - 1
    ));
    assert!(worldgen::testset::is_test_seed(worldgen::TEST_SEED_BASE));
    let set = TestSet::generated(
        Kind::MultiCorner,
        GeneratedSize {
            worlds: 5,
            starts: 1,
            first: 0,
        },
        &WorldParams::default(),
    )
    .unwrap();
    for w in &set.worlds {
        let worldgen::testset::WorldSource::Spec(spec) = &w.source else {
            unreachable!()
        };
        assert!(spec.seed() >= worldgen::TEST_SEED_BASE);
    }
}

/// Regression: the three multi-corner worlds of the code's generator from
/// held-out index 418486 on are all straight, so no start passes a corner;
/// the set is refused with the typed `Empty` error (the property above once
/// found this and unwrapped it).
#[test]
fn straight_code_worlds_give_the_typed_no_start_error() {
    let size = GeneratedSize {
        worlds: 3,
        starts: 5,
        first: 418_486,
    };
    let params = WorldParams {
        generator: Generator::Code,
        ..WorldParams::default()
    };
    match TestSet::generated(Kind::MultiCorner, size, &params) {
        Err(worldgen::testset::TestSetError::Empty { what, .. }) => assert_eq!(what, "start"),
        other => panic!("expected the no-start error, got {other:?}"),
    }
}
