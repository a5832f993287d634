//! The kernel paths give the same bits, and the batched evaluator gives the
//! outcome of running the starts one by one.

use agent::kernels::{with_path, KernelPath};
use agent::{evaluate, preset, train, Config, Network, TrainResult, Workspace};
use rand::Rng;
use worldgen::task::{Action, Env, Outcome};
use worldgen::{TestSet, WorldSpec};

/// `preset` trained for `episodes` episodes on the static world with seed 5,
/// with minibatches of `batch_size` rows where given.
fn trained(preset_name: &str, episodes: u32, batch_size: Option<usize>) -> TrainResult {
    let mut config = preset(preset_name).unwrap();
    config.episodes = episodes;
    if let Some(b) = batch_size {
        config.dqn.batch_size = b;
    }
    let worlds = [WorldSpec::static_world().generate()];
    train(&config, &worlds, 5, None, |_| {}).unwrap()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Trains `preset_name` on every kernel path this machine supports and checks
/// that the final weights, the episode statistics and the step counts are the
/// same bits everywhere.
fn check_paths_agree(preset_name: &str, episodes: u32) {
    check_paths_agree_with(preset_name, episodes, None)
}

/// [`check_paths_agree`] with minibatches of `batch_size` rows where given.
fn check_paths_agree_with(preset_name: &str, episodes: u32, batch_size: Option<usize>) {
    let paths = KernelPath::supported();
    let runs: Vec<(KernelPath, TrainResult)> = paths
        .iter()
        .map(|&p| {
            let run = with_path(p, || trained(preset_name, episodes, batch_size));
            (p, run.unwrap())
        })
        .collect();
    let (first_path, first) = &runs[0];
    assert!(first.learn_steps > 0, "{preset_name}: the run must learn");
    let want = bits(first.checkpoint.network.params());
    for (p, r) in &runs[1..] {
        assert_eq!(
            r.env_steps, first.env_steps,
            "{preset_name}: {p} vs {first_path}"
        );
        assert_eq!(
            r.learn_steps, first.learn_steps,
            "{preset_name}: {p} vs {first_path}"
        );
        assert_eq!(
            bits(r.checkpoint.network.params()),
            want,
            "{preset_name}: weights on {p} differ from {first_path}"
        );
        let trace = |t: &TrainResult| -> Vec<(Option<u32>, Option<u32>, u32)> {
            let f = |v: Option<f32>| v.map(f32::to_bits);
            t.episodes
                .iter()
                .map(|e| (f(e.loss_mean), f(e.max_abs_q), e.steps))
                .collect()
        };
        assert_eq!(
            trace(r),
            trace(first),
            "{preset_name}: losses, |Q| or steps on {p}"
        );
    }
}

#[test]
fn best_trains_to_the_same_bits_on_every_kernel_path() {
    check_paths_agree("best", 40);
}

#[test]
fn conv_trains_to_the_same_bits_on_every_kernel_path() {
    check_paths_agree("conv", 20);
}

#[test]
fn drqn_trains_to_the_same_bits_on_every_kernel_path() {
    // minibatches of 6 windows, not 32: one group of four samples and a tail
    // of two, so that both code paths of the batched kernels run; on the
    // portable path (one-lane `fmaf` calls) this test was the longest of CI's
    // fast tier: 102.7 s with 32 (a build sharing the 2-core EPYC), 24 s
    // alone with 6
    check_paths_agree_with("drqn", 12, Some(6));
}

#[test]
fn a2c_gru_trains_to_the_same_bits_on_every_kernel_path() {
    check_paths_agree("a2c-gru", 40);
}

#[test]
fn ppo_gru_trains_to_the_same_bits_on_every_kernel_path() {
    check_paths_agree("ppo-gru", 20);
}

#[test]
fn visit_trace_trains_to_the_same_bits_on_every_kernel_path() {
    check_paths_agree("visit-trace", 20);
}

#[test]
fn seen_map_trains_to_the_same_bits_on_every_kernel_path() {
    // minibatches of 6 rows, as for drqn above (alone: 32.8 s with 32 rows,
    // 2.3 s with 6)
    check_paths_agree_with("seen-map", 20, Some(6));
}

/// The starts of `set`, run one by one with single-input forward passes: the
/// definition the batched evaluator must match.
fn one_by_one(
    net: &Network,
    config: &Config,
    set: &TestSet,
    eps: f32,
    seed: u64,
) -> Vec<(Outcome, u32, Vec<[f32; 4]>)> {
    let world = WorldSpec::static_world().generate();
    let Network::Mlp(mlp) = net else {
        panic!("an MLP");
    };
    let mut ws = Workspace::new(mlp.sizes(), 1);
    let mut out = Vec::new();
    for (i, st) in set.starts.iter().enumerate() {
        let mut r = agent::rng::stream(seed, agent::rng::EVAL + i as u64);
        let mut env = Env::new(&world, config.env).unwrap();
        let mut hist = agent::ActionHistory::for_config(config);
        hist.reset();
        env.reset(st.point()).unwrap();
        let mut qs = Vec::new();
        loop {
            let mut input = env.observation().to_vec();
            input.extend_from_slice(hist.features());
            let mut q = [0.0f32; 4];
            mlp.q_values(&input, &mut ws, &mut q);
            let a = if r.random::<f32>() < eps {
                r.random_range(0..Action::COUNT)
            } else {
                agent::argmax(&q)
            };
            qs.push(q);
            hist.push(Action::from_index(a));
            let s = env.step(Action::from_index(a));
            if s.done() {
                out.push((s.outcome, env.steps(), qs));
                break;
            }
        }
    }
    out
}

#[test]
fn batched_evaluation_equals_running_the_starts_one_by_one() {
    let run = trained("best", 60, None);
    let config = &run.checkpoint.config;
    let world = WorldSpec::static_world().generate();
    let set = TestSet::standard();
    for (eps, seed) in [(0.1f32, 3u64), (0.0, 0), (1.0, 9)] {
        let got = evaluate(
            &run.checkpoint.network,
            config,
            &set,
            std::slice::from_ref(&world),
            eps,
            seed,
        )
        .unwrap();
        let want = one_by_one(&run.checkpoint.network, config, &set, eps, seed);
        assert_eq!(got.episodes.len(), want.len());
        for (e, (outcome, steps, qs)) in got.episodes.iter().zip(&want) {
            assert_eq!(
                (e.outcome, e.steps),
                (*outcome, *steps),
                "eps {eps}, start {:?}",
                e.start
            );
            assert_eq!(&e.q_values, qs, "eps {eps}, start {:?}", e.start);
        }
    }
}
