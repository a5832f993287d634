//! Slow tier (feature `slow-tests`, `./scripts/test --slow`): learning
//! regressions of the MLP agent, each training for hundreds of episodes over
//! 8 seeds and comparing the learned success with a floor.

use agent::{evaluate, preset, train};
use worldgen::{TestSet, World, WorldSpec};

fn static_world() -> World {
    WorldSpec::static_world().generate()
}

/// Trains `config` on `worlds` with seeds 0..8 in parallel and scores each final
/// network on `set` with epsilon 0.1 (evaluation seed = run seed): (seed,
/// diverged, success rate) per seed, in seed order.
fn success_over_seeds_0_to_8(
    config: &agent::Config,
    worlds: &[World],
    set: &TestSet,
) -> Vec<(u64, bool, f64)> {
    // one thread per seed; the results are gathered in seed order
    std::thread::scope(|scope| {
        let runs: Vec<_> = (0..8u64)
            .map(|seed| {
                scope.spawn(move || {
                    let r = train(config, worlds, seed, None, |_| {}).unwrap();
                    let rate = evaluate(&r.checkpoint.network, config, set, worlds, 0.1, seed)
                        .unwrap()
                        .success_rate;
                    (seed, r.is_diverged(), rate)
                })
            })
            .collect();
        runs.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Learning regression: `best` (the report's best agent as the authors' code ran
/// it: average:4 history, proportional replay 0.5, L2 1e-4, with the code's
/// optimiser, history storage, batches and episode rules; see `agent::preset`)
/// trained for the full 1000 episodes on the static world (Fig. 1) with seeds
/// 0..8, scored on `standard` with epsilon 0.1.
///
/// Measured (this build, with the code's learning start of 1000 filed
/// transitions): 0.939, 0.970, 0.818, 0.242, 0.364, 0.091, 0.788 and 0.667 for
/// seeds 0..8, a mean of 0.610 with a standard error of 0.118 (sample standard
/// deviation 0.334 over 8). The floor is that mean minus one standard error,
/// 0.492. The report gives 0.91 +- 0.12 (IV-A); over 20 seeds this preset gets
/// 0.76 +- 0.25 (RESULTS.md).
#[test]
fn best_learns_the_static_world() {
    let config = preset("best").unwrap();
    let worlds = [static_world()];
    let set = TestSet::standard();
    let runs = success_over_seeds_0_to_8(&config, &worlds, &set);
    for &(seed, diverged, _) in &runs {
        assert!(!diverged, "seed {seed}");
    }
    let rates: Vec<f64> = runs.iter().map(|r| r.2).collect();
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    assert!(mean >= 0.492, "mean success {mean:.3} from {rates:?}");
}

/// Layout `w12` of the stored static-layouts run (in the git history, drawn by
/// its `make_layouts.py`): one of 30 worlds that meet everything the report says of
/// Fig. 1, with a short path (71 cells): the vertical leg at x = 61 from row 4 to
/// the corner at row 63, the target at rows 12..=14, the horizontal leg from
/// x = 50 to the corner. Its path is gray 128, as in the stored run's PNG
/// (worlds made by `World::blank` now default to Fig. 1's 150).
fn short_path_world() -> World {
    let mut w = World::blank(70, 70).unwrap().with_path_level(128).unwrap();
    for y in 4..=63 {
        w.set(glam::IVec2::new(61, y), worldgen::Cell::Path);
    }
    for x in 50..=61 {
        w.set(glam::IVec2::new(x, 63), worldgen::Cell::Path);
    }
    for y in 12..=14 {
        w.set(glam::IVec2::new(61, y), worldgen::Cell::Target);
    }
    w
}

/// Learning regression at the report's level: on a world with a short path
/// (above), Table IV's best agent read from the text (`text`) with seeds 0..8 reaches 0.84 on average over a
/// 33-start set drawn as `standard` (20 seeds: 0.83 +- 0.07; the report, on its
/// own world: 0.91 +- 0.12). The floor, 0.75, is the report's figure less
/// about one of its standard deviations. Our static world's longer path (91
/// cells) keeps `text` near 0.46 there; RESULTS.md, "Static-world geometry".
/// (The test is about the text's agent and the world's geometry, so it runs
/// `text`, not the code-faithful `best`.)
#[test]
fn text_reaches_the_reports_level_on_a_short_path_world() {
    use worldgen::testset::{StartFilter, WorldSource};
    let config = preset("text").unwrap();
    let world = short_path_world();
    // the world of the stored run folders, pixel for pixel
    assert_eq!(
        world.sha256(),
        "4a1aa673f8d47eb8c61a94d577f935903308f97a5e7ff6cf6217e91f8ec533d6"
    );
    let set = TestSet::from_worlds(
        "w12",
        "33 starts drawn as standard",
        vec![(WorldSource::File("w12/layout-12.png".into()), world.clone())],
        StartFilter::Any,
        Some(33),
    )
    .unwrap();
    let worlds = [world];
    let rates: Vec<f64> = success_over_seeds_0_to_8(&config, &worlds, &set)
        .iter()
        .map(|r| r.2)
        .collect();
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    assert!(mean >= 0.75, "mean success {mean:.3} from {rates:?}");
}
