//! The scripted reference policies, scored through the evaluator as
//! bench-suite scores them.

use agent::scripted::Scripted;
use agent::{Config, Evaluation, Evaluator};
use worldgen::testset::{GeneratedSize, WorldSource};
use worldgen::{Kind, TestSet, World, WorldParams};

fn run(set: &TestSet, kind: Scripted) -> Evaluation {
    let worlds: Vec<World> = set
        .worlds
        .iter()
        .map(|w| match &w.source {
            WorldSource::Spec(s) => s.generate(),
            _ => unreachable!("built-in sets are generated"),
        })
        .collect();
    Evaluator::new(set, &worlds, &Config::default())
        .unwrap()
        .run_scripted(kind, 1)
        .unwrap()
}

#[test]
fn oracle_takes_exactly_the_shortest_distance() {
    let set = TestSet::standard();
    let e = run(&set, Scripted::Oracle);
    for (ep, st) in e.episodes.iter().zip(&set.starts) {
        assert!(ep.success);
        assert_eq!(ep.steps, st.distance);
    }
}

#[test]
fn follow_reaches_the_target_on_every_start_of_random_worlds() {
    let size = GeneratedSize {
        worlds: 20,
        starts: 10,
        first: 0,
    };
    for kind in [Kind::OneCorner, Kind::MultiCorner] {
        let set = TestSet::generated(kind, size, &WorldParams::default()).unwrap();
        let e = run(&set, Scripted::Follow);
        let ok = e.episodes.iter().filter(|e| e.success).count();
        assert_eq!(ok, e.episodes.len(), "{kind}: {ok} of {}", e.episodes.len());
    }
}

#[test]
fn random_rarely_succeeds() {
    let set = TestSet::standard();
    let e = run(&set, Scripted::Random);
    let ok = e.episodes.iter().filter(|e| e.success).count();
    assert!(ok < set.starts.len() / 2, "{ok}");
}

#[test]
fn scripted_names_round_trip() {
    for s in Scripted::ALL {
        assert_eq!(Scripted::from_name(s.name()), Some(s));
    }
    assert_eq!(Scripted::from_name("best"), None);
}
