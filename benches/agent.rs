//! Benchmarks of the agent crate: the core's FMA peak (and its rate when each
//! FMA reads a row from memory), one forward pass, environment steps, one
//! learning step (of `best`, `visit-trace`, `seen-map`, `conv` and `drqn`), one
//! actor-critic update (`a2c-gru`, `ppo-gru`) and whole training runs (`best`,
//! `a2c-gru`). Each checks its own result so that a fast wrong answer fails.
//!
//! `agent/peak/fma`, `agent/peak/fma-rows`, `agent/forward/65-64-4` and the MLP
//! learning steps report their throughput in floating-point operations per
//! second (criterion's "elem/s"): the learning steps count the dense work of
//! the step ([`dense_learn_flops`]; the kernels skip zero terms, so they do
//! less), so their figure divided by the peak's is the step's share of the
//! core's peak; the forward pass counts the work its kernels do, so its figure
//! divided by `fma-rows`' is its share of the bound on sums whose rows come
//! from memory. The kernel path is the fastest this
//! machine supports (printed first); `PATHSEARCH_BENCH_KERNELS=portable` (or
//! `avx2-fma`) runs every bench on another path.
//!
//! Run with `cargo bench -p pathsearch-benches --bench agent`.

use agent::kernels::{self, KernelPath};
use agent::{preset, run_episode, train, ActorCritic, Agent, DrqnAgent, Learner, Workspace};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;
use worldgen::task::{Action, Env, EnvConfig, StartSampler};
use worldgen::WorldSpec;

/// Sets the kernel path from `PATHSEARCH_BENCH_KERNELS` (if set) and prints it.
fn kernel_path() -> KernelPath {
    if let Ok(name) = std::env::var("PATHSEARCH_BENCH_KERNELS") {
        let path = KernelPath::from_name(&name).expect("PATHSEARCH_BENCH_KERNELS: a path name");
        kernels::set_default_path(path).expect("a supported path");
    }
    let path = kernels::active_path();
    eprintln!("kernel path: {path}");
    path
}

/// Iterations of one `agent/peak/fma` call.
const PEAK_ITERATIONS: u64 = 100_000;

/// The core's fused multiply-add peak on the active kernel path: independent
/// chains over full vectors, counted as 2 operations per lane.
fn peak(c: &mut Criterion) {
    kernel_path();
    let step = 1.0 / (1u32 << 20) as f32;
    let (_, flops) = kernels::peak_fma(1, 1.0, step);
    let mut g = c.benchmark_group("agent/peak");
    g.throughput(Throughput::Elements(flops * PEAK_ITERATIONS));
    g.bench_function("fma", |b| {
        b.iter(|| {
            let (sum, n) = kernels::peak_fma(PEAK_ITERATIONS, black_box(1.0), black_box(step));
            // every lane ends at exactly iterations * step
            let lanes = n / (2 * PEAK_ITERATIONS);
            assert_eq!(sum, (lanes * PEAK_ITERATIONS) as f64 * step as f64);
            black_box(sum)
        })
    });
    // the same units fed from memory: two sums of 64 outputs at once, each
    // fused multiply-add reading its row of a 65 x 64 matrix (the first
    // layer's weights' shape), as the wide layers' pair loop does
    let w = kernels::ROWS_WIDTH;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mat: kernels::Floats = (0..65 * w)
        .map(|i| ((i % 97) as f32 - 48.0) / 64.0)
        .collect();
    let idx: Vec<u32> = (0..2 * ROWS_TERMS)
        .map(|_| rng.random_range(0..65))
        .collect();
    let vals: Vec<f32> = (0..2 * ROWS_TERMS)
        .map(|k| if k % 3 == 0 { 0.5 } else { 1.0 })
        .collect();
    // the sums in f64, to check each call's within rounding
    let mut want = vec![0.0f64; 2 * w];
    for (k, (&i, &c)) in idx.iter().zip(&vals).enumerate() {
        for j in 0..w {
            want[(k % 2) * w + j] += c as f64 * mat[i as usize * w + j] as f64;
        }
    }
    let terms = kernels::RowTerms::new(65, idx, vals).expect("rows of the matrix");
    let mut out = vec![0.0f32; 2 * w];
    let flops = kernels::peak_fma_rows(&mat, &terms, &mut out);
    g.throughput(Throughput::Elements(flops));
    g.bench_function("fma-rows", |b| {
        b.iter(|| {
            out.fill(f32::NAN);
            kernels::peak_fma_rows(black_box(&mat), black_box(&terms), &mut out);
            for (o, w) in out.iter().zip(&want) {
                assert!((*o as f64 - w).abs() < 1e-2, "{o} against {w}");
            }
            black_box(out[0])
        })
    });
    g.finish();
}

/// Terms per sum of one `agent/peak/fma-rows` call.
const ROWS_TERMS: usize = 4096;

/// Floating-point operations of one dense learning step of an MLP of `sizes`
/// on a batch of `batch`: two forward passes (online on the states, target on
/// the next states) of `2 * batch * inputs * outputs` per layer, the weight
/// gradient of every layer and the input gradient of every layer but the
/// first, each as much again. (65-64-4, batch 32: 864,256.)
fn dense_learn_flops(sizes: &[usize], batch: usize) -> u64 {
    let layer: Vec<u64> = sizes
        .windows(2)
        .map(|p| 2 * (batch * p[0] * p[1]) as u64)
        .collect();
    let all: u64 = layer.iter().sum();
    2 * all + all + layer[1..].iter().sum::<u64>()
}

/// One forward pass of `best`'s network (65-64-4) on a minibatch of 32 from
/// its replay, counting the work its kernels do: 2 operations per non-zero
/// input and hidden unit in the first layer, and per hidden value and Q-value
/// in the second (which runs over all its inputs). Divided by
/// `agent/peak/fma-rows`, the share of the bound on sums whose rows come from
/// memory.
fn forward(c: &mut Criterion) {
    kernel_path();
    let agent = trained_agent("best");
    let net = agent.network();
    assert_eq!(net.sizes(), &[65, 64, 4]);
    let mut batch = agent::Batch::default();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let truncation = agent.config().dqn.truncation;
    assert_eq!(
        agent.replay().sample(32, &mut rng, &mut batch, truncation),
        32
    );
    let nonzero = batch.x.iter().filter(|&&v| v != 0.0).count();
    eprintln!("agent/forward/65-64-4: {nonzero} non-zero inputs of 32 x 65");
    let flops = 2 * (nonzero * 64 + 32 * 64 * 4) as u64;
    // each row's Q-values on its own, to check the batched pass by
    let mut ws = Workspace::new(net.sizes(), 32);
    let mut want = vec![0.0f32; 32 * 4];
    for (x, q) in batch.x.chunks_exact(65).zip(want.chunks_exact_mut(4)) {
        net.q_values(x, &mut ws, q);
    }
    let mut g = c.benchmark_group("agent/forward");
    g.throughput(Throughput::Elements(flops));
    g.bench_function("65-64-4", |b| {
        b.iter(|| {
            let q = net.forward(black_box(&batch.x), 32, &mut ws);
            assert_eq!(q, &want[..]);
            black_box(q[0])
        })
    });
    g.finish();
}

/// Steps per iteration of the environment benchmark.
const ENV_STEPS: u64 = 10_000;

fn env_step(c: &mut Criterion) {
    let world = WorldSpec::static_world().generate();
    let mut env = Env::new(&world, EnvConfig::default()).unwrap();
    let sampler = StartSampler::new(&world, 7, 0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let start = sampler.sample(0, &mut rng);
    env.reset(start).unwrap();
    let mut g = c.benchmark_group("agent/env-step");
    g.throughput(Throughput::Elements(ENV_STEPS));
    g.bench_function("random", |b| {
        b.iter(|| {
            // a random policy: 2 bits of a ChaCha8 word per action
            let mut moved = 0u64;
            let mut episodes = 0u64;
            let mut bits = 0u64;
            for k in 0..ENV_STEPS {
                if k % 32 == 0 {
                    bits = rng.next_u64();
                }
                let a = Action::from_index((bits & 3) as usize);
                bits >>= 2;
                let before = env.position();
                let s = env.step(a);
                moved += (env.position() != before) as u64;
                black_box(env.observation());
                if s.done() {
                    episodes += 1;
                    let start = sampler.sample(0, &mut rng);
                    env.reset(start).unwrap();
                }
            }
            assert_eq!(moved, ENV_STEPS, "every step moves the agent");
            black_box(episodes)
        })
    });
    g.finish();
}

/// Trains `agent` (built for `config`) for 60 episodes on the static world,
/// through the runner's episode loop.
fn warm_up(agent: &mut dyn Learner, config: &agent::Config) {
    let world = WorldSpec::static_world().generate();
    let mut env = Env::new(&world, config.env).unwrap();
    let sampler = StartSampler::new(&world, 7, config.expansion_episodes).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for e in 0..60 {
        agent.set_epsilon(config.epsilon.at(e, config.episodes));
        let start = sampler.sample(e, &mut rng);
        run_episode(agent, &mut env, start, &mut (), &mut 0.0).unwrap();
    }
}

/// An agent of preset `name` after a few training episodes on the static world,
/// so that its replay holds rewarding and other transitions and its weights are
/// trained.
fn trained_agent(name: &str) -> Agent {
    let config = preset(name).unwrap();
    let mut agent = Agent::new(&config, 3).unwrap();
    warm_up(&mut agent, &config);
    let (rewarding, other) = agent.replay().lens();
    assert!(rewarding > 0 && other > 0, "{rewarding} {other}");
    agent
}

fn learn_step(c: &mut Criterion) {
    kernel_path();
    let mut agent = trained_agent("best");
    assert_eq!(agent.network().sizes(), &[65, 64, 4]);
    assert_eq!(dense_learn_flops(&[65, 64, 4], 32), 864_256);
    let mut g = c.benchmark_group("agent/learn-step");
    g.throughput(Throughput::Elements(dense_learn_flops(&[65, 64, 4], 32)));
    g.bench_function("65-64-4", |b| {
        b.iter(|| {
            let loss = agent.learn().unwrap().expect("the replay is not empty");
            assert!(loss.is_finite() && loss >= 0.0, "{loss}");
            black_box(loss)
        })
    });
    // `visit-trace`: the 49 trace cells follow the view and the 16 history
    // features, 114 inputs; the trace of a stored state is part of its input
    let mut agent = trained_agent("visit-trace");
    assert_eq!(agent.network().sizes(), &[49 + 16 + 49, 64, 4]);
    g.throughput(Throughput::Elements(dense_learn_flops(&[114, 64, 4], 32)));
    g.bench_function("trace-114-64-4", |b| {
        b.iter(|| {
            let loss = agent.learn().unwrap().expect("the replay is not empty");
            assert!(loss.is_finite() && loss >= 0.0, "{loss}");
            black_box(loss)
        })
    });
    // `seen-map`: the 15 x 15 map's pixels, seen mask and visits (675 inputs)
    // follow the view and the 16 history features, 740 inputs; a stored
    // state's map is decoded from its codes into the batch
    let mut agent = trained_agent("seen-map");
    assert_eq!(agent.network().sizes(), &[49 + 16 + 675, 64, 4]);
    let mut batch = agent::Batch::default();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let rows = agent
        .replay()
        .sample(32, &mut rng, &mut batch, agent::Truncation::Bootstrap);
    assert!(rows > 0);
    for row in batch.x.chunks_exact(740).take(rows) {
        // every stored map has the state's own view in its seen mask, and the
        // agent's cell among its visits
        let (seen, visits) = (&row[65 + 225..65 + 450], &row[65 + 450..]);
        assert!(seen.iter().sum::<f32>() >= 49.0);
        assert_eq!(visits[7 * 15 + 7], 1.0);
    }
    g.throughput(Throughput::Elements(dense_learn_flops(&[740, 64, 4], 32)));
    g.bench_function("seen-map-740-64-4", |b| {
        b.iter(|| {
            let loss = agent.learn().unwrap().expect("the replay is not empty");
            assert!(loss.is_finite() && loss >= 0.0, "{loss}");
            black_box(loss)
        })
    });
    // `conv`: one conv layer of 8 filters 3x3 over the 7x7 view (5x5x8 = 200
    // features) and the 16 history features into 64 hidden neurons; batch 32,
    // RMSProp, as `best`
    let mut agent = trained_agent("conv");
    assert_eq!(agent.network().sizes(), &[200 + 16, 64, 4]);
    assert_eq!(agent.network().front_end().param_count(), 80);
    assert_eq!(agent.config().dqn.batch_size, 32);
    let conv_kernels = |a: &Agent| a.network().params()[..72].to_vec();
    g.throughput(Throughput::Elements(1));
    g.bench_function("conv8x3-200-64-4", |b| {
        b.iter(|| {
            let before = conv_kernels(&agent);
            let loss = agent.learn().unwrap().expect("the replay is not empty");
            assert!(loss.is_finite() && loss >= 0.0, "{loss}");
            // the step reaches the conv kernels, and they stay finite
            let after = conv_kernels(&agent);
            assert!(after != before && after.iter().all(|w| w.is_finite()));
            black_box(loss)
        })
    });
    g.finish();
}

/// A `drqn` learner after a few training episodes on the static world (replay
/// with rewarding and other episodes, trained weights).
fn trained_drqn() -> DrqnAgent {
    let mut config = preset("drqn").unwrap();
    // a learning step every 32 environment steps while warming up, not every
    // 4: a step costs the same whatever the weights, and the 60 episodes'
    // steps took 30 s of every run of this bench, also in CI's test mode
    config.dqn.learn_every = 32;
    let mut agent = DrqnAgent::new(&config, 3).unwrap();
    warm_up(&mut agent, &config);
    let (rewarding, other) = agent.replay().lens();
    assert!(rewarding > 0 && other > 0, "{rewarding} {other}");
    assert!(agent.learn_steps() > 0);
    agent
}

/// One DRQN learning step: 32 windows of 8 burn-in + 16 training steps through a
/// GRU of 64 units (target net over 25 steps, online over 24, BPTT over 16).
fn learn_step_drqn(c: &mut Criterion) {
    let mut agent = trained_drqn();
    assert_eq!(agent.network().sizes(), &[65, 64, 4]);
    let r = agent.config().network.recurrent.clone().unwrap();
    assert_eq!((r.burn_in, r.train_len), (8, 16));
    assert_eq!(agent.config().dqn.batch_size, 32);
    let mut g = c.benchmark_group("agent/learn-step");
    g.throughput(Throughput::Elements(1));
    g.bench_function("drqn-gru64", |b| {
        b.iter(|| {
            let before = agent.network().params()[0];
            let loss = agent.learn().unwrap().expect("the replay is not empty");
            assert!(loss.is_finite() && loss >= 0.0, "{loss}");
            black_box(before);
            black_box(loss)
        })
    });
    g.finish();
}

/// One A2C update of `a2c-gru` (and one PPO update of `ppo-gru`): 16 environments x 16 steps, the GRU of 64
/// units run over the rollout (forward, then BPTT over all 16 steps), GAE,
/// the loss gradient and RMSProp. The learner first trains for 40 rollouts
/// on the static world; every iteration then updates on the same rollout.
fn update_a2c(c: &mut Criterion) {
    let config = preset("a2c-gru").unwrap();
    let worlds = [WorldSpec::static_world().generate()];
    let mut learner = ActorCritic::new(&config, &worlds, 3).unwrap();
    for _ in 0..40 {
        learner.collect().unwrap();
        learner.update().unwrap();
    }
    learner.collect().unwrap();
    assert_eq!(learner.network().sizes(), &[65, 64, 5]);
    let mut g = c.benchmark_group("agent/a2c-update");
    g.throughput(Throughput::Elements(1));
    g.bench_function("gru64-16x16", |b| {
        b.iter(|| {
            let s = learner.update().unwrap().expect("a full rollout");
            assert_eq!(s.transitions, 16 * 16);
            assert!(s.loss.is_finite() && s.grad_norm.is_finite() && s.grad_norm > 0.0);
            black_box(s)
        })
    });
    g.finish();
    // PPO: 4 epochs x 4 minibatches of 2 lanes x 128 steps (`ppo-gru`)
    let config = preset("ppo-gru").unwrap();
    let mut learner = ActorCritic::new(&config, &worlds, 3).unwrap();
    for _ in 0..5 {
        learner.collect().unwrap();
        learner.update().unwrap();
    }
    learner.collect().unwrap();
    let mut g = c.benchmark_group("agent/ppo-update");
    g.throughput(Throughput::Elements(1));
    g.bench_function("gru64-8x128-4x4", |b| {
        b.iter(|| {
            let s = learner.update().unwrap().expect("a full rollout");
            assert_eq!((s.transitions, s.steps), (8 * 128, 16));
            assert!(s.loss.is_finite() && s.grad_norm.is_finite() && s.grad_norm > 0.0);
            black_box(s)
        })
    });
    g.finish();
}

fn train_best(c: &mut Criterion) {
    let config = preset("best").unwrap();
    let worlds = [WorldSpec::static_world().generate()];
    let mut g = c.benchmark_group("agent/train");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    g.sampling_mode(criterion::SamplingMode::Flat);
    g.bench_function("best/static-1000", |b| {
        b.iter(|| {
            // the same seed every time: the same work, bit for bit
            let r = train(&config, &worlds, 0, None, |_| {}).unwrap();
            assert_eq!(r.episodes.len(), 1000);
            let successes = r.episodes.iter().filter(|e| e.success).count();
            assert!(successes > 0 && !r.is_diverged());
            black_box(r.env_steps)
        })
    });
    let config = preset("a2c-gru").unwrap();
    g.bench_function("a2c-gru/static-1000", |b| {
        b.iter(|| {
            let r = train(&config, &worlds, 0, None, |_| {}).unwrap();
            assert_eq!(r.episodes.len(), 1000);
            let successes = r.episodes.iter().filter(|e| e.success).count();
            assert!(successes > 500 && !r.is_diverged(), "{successes}");
            black_box(r.env_steps)
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    peak,
    forward,
    env_step,
    learn_step,
    learn_step_drqn,
    update_a2c,
    train_best
);
criterion_main!(benches);
