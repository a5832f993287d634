//! The seed split: training worlds use seeds below 2^63, held-out worlds
//! 2^63 + i. A held-out range that would pass 2^64 - 1 is refused, never
//! wrapped onto training seeds.

use proptest::prelude::*;
use worldgen::testset::{heldout_seeds, is_test_seed, GeneratedSize, TestSetError};
use worldgen::{Kind, TestSet, WorldParams, TEST_SEED_BASE};

fn seeds_of(set: &TestSet) -> Vec<u64> {
    set.worlds
        .iter()
        .map(|w| match &w.source {
            worldgen::testset::WorldSource::Spec(s) => s.seed(),
            other => panic!("generated sets name worlds by spec, not {other:?}"),
        })
        .collect()
}

fn generated(first: u64, worlds: u32) -> Result<TestSet, TestSetError> {
    let size = GeneratedSize {
        worlds,
        starts: 1,
        first,
    };
    TestSet::generated(Kind::OneCorner, size, &WorldParams::default())
}

#[test]
fn first_of_2_pow_63_is_refused_not_wrapped_onto_training_seeds() {
    // --first 9223372036854775808 used to wrap onto seeds 0, 1, ...
    let e = generated(1 << 63, 100).unwrap_err();
    assert!(matches!(e, TestSetError::SeedOverflow { .. }), "{e}");
    assert!(e.to_string().contains("at most 2^63"), "{e}");
    assert!(matches!(
        generated(u64::MAX, 1),
        Err(TestSetError::SeedOverflow { .. })
    ));
}

#[test]
fn the_last_held_out_seeds_are_usable() {
    let set = generated((1 << 63) - 2, 2).unwrap();
    assert_eq!(seeds_of(&set), vec![u64::MAX - 1, u64::MAX]);
    assert!(matches!(
        generated((1 << 63) - 2, 3),
        Err(TestSetError::SeedOverflow { .. })
    ));
}

proptest! {
    #[test]
    fn held_out_ranges_stay_in_the_held_out_half(
        first in prop_oneof![any::<u64>(), (0u64..=1000).prop_map(|d| (1u64 << 63) - d)],
        worlds in prop_oneof![1u64..=10_000, any::<u64>()],
    ) {
        let fits = first as u128 + worlds as u128 <= 1u128 << 63;
        match heldout_seeds(first, worlds) {
            Ok(r) => {
                prop_assert!(fits);
                prop_assert_eq!(*r.start(), TEST_SEED_BASE + first);
                prop_assert_eq!(r.end() - r.start(), worlds - 1);
                prop_assert!(is_test_seed(*r.start()) && is_test_seed(*r.end()));
            }
            Err(e) => {
                prop_assert!(!fits, "{e}");
                let is_overflow = matches!(e, TestSetError::SeedOverflow { .. });
                prop_assert!(is_overflow);
            }
        }
    }

    #[test]
    fn generated_sets_use_only_held_out_seeds(first in (0u64..=6).prop_map(|d| (1u64 << 63) - d), worlds in 1u32..=4) {
        match generated(first, worlds) {
            Ok(set) => {
                let seeds = seeds_of(&set);
                prop_assert_eq!(seeds.len(), worlds as usize);
                prop_assert!(seeds.iter().all(|&s| is_test_seed(s)));
                prop_assert!(seeds.windows(2).all(|p| p[1] == p[0] + 1));
            }
            Err(e) => prop_assert!(first as u128 + worlds as u128 > 1u128 << 63, "{e}"),
        }
    }
}
