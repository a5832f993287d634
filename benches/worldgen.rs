//! Benchmarks of world generation, PNG encoding and view extraction.
//! Each asserts its result inside the measured closure's setup so that a fast
//! wrong answer fails.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use worldgen::task::{Action, Env, EnvConfig};
use worldgen::{Kind, Layout, World, WorldParams, WorldSpec};

fn generation(c: &mut Criterion) {
    let mut g = c.benchmark_group("worldgen");
    g.throughput(Throughput::Elements(1));
    for (name, kind, any_angle) in [
        ("static", Kind::Static, false),
        ("one-corner", Kind::OneCorner, false),
        ("rotated", Kind::Rotated, false),
        ("rotated-any-angle", Kind::Rotated, true),
        ("multi-corner", Kind::MultiCorner, false),
    ] {
        let params = WorldParams {
            any_angle,
            ..WorldParams::default()
        };
        // correctness: a sample of seeds validates and has the right shape
        for seed in 0..32 {
            let w = WorldSpec::new(kind, seed, &params).unwrap().generate();
            w.validate().unwrap();
            assert!(!Layout::from_world(&w).unwrap().corners.is_empty());
        }
        let mut seed = 0u64;
        g.bench_function(BenchmarkId::new(name, 70), |b| {
            b.iter(|| {
                seed = seed.wrapping_add(1);
                let spec = WorldSpec::new(kind, black_box(seed), &params).unwrap();
                black_box(spec.generate())
            })
        });
    }
    g.finish();
}

fn png(c: &mut Criterion) {
    let world = WorldSpec::new(Kind::MultiCorner, 7, &WorldParams::default())
        .unwrap()
        .generate();
    let bytes = world.to_png();
    assert_eq!(World::from_png(&bytes, Some((70, 70))).unwrap(), world);
    c.bench_function("worldgen/png-encode/70", |b| {
        b.iter(|| black_box(black_box(&world).to_png()))
    });
    c.bench_function("worldgen/png-decode/70", |b| {
        b.iter(|| black_box(World::from_png(black_box(&bytes), Some((70, 70))).unwrap()))
    });
}

fn view(c: &mut Criterion) {
    let world = WorldSpec::static_world().generate();
    let mut env = Env::new(&world, EnvConfig::default()).unwrap();
    // correctness: on the vertical leg the view's middle column is path
    let obs = env.reset(glam::IVec2::new(15, 45)).unwrap();
    assert!((0..7).all(|r| obs[r * 7 + 3] == 0.5));
    let mut i = 0u32;
    c.bench_function("worldgen/view/7x7", |b| {
        b.iter(|| {
            // alternate left and right so the agent stays on the map
            i = i.wrapping_add(1);
            let a = if i.is_multiple_of(2) {
                Action::Left
            } else {
                Action::Right
            };
            black_box(env.step(a));
            black_box(env.observation()[24])
        })
    });
}

criterion_group!(benches, generation, png, view);
criterion_main!(benches);
