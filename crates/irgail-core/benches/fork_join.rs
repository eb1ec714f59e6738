//! The cost of one hand-over to the fork-join pool's worker and back, which every vectorised env
//! step and every PPO minibatch pays: an empty job, and two jobs of about 12 µs of arithmetic
//! each, on the pool's two threads against one after the other on one thread.
use criterion::{criterion_group, criterion_main, Criterion};
use irgail_core::fork_join::{both, ForkJoin};
use std::hint::black_box;

fn work(seed: u64) -> u64 {
    // About 12 µs of dependent integer arithmetic (measured here), not vectorisable.
    (0..4000u64).fold(seed, |a, k| {
        black_box(a.wrapping_mul(6364136223846793005).wrapping_add(k))
    })
}

fn bench(c: &mut Criterion) {
    let pool = ForkJoin::new(2).expect("two threads");
    c.bench_function("fork_join/empty round trip", |b| {
        b.iter(|| {
            pool.run(&|i| {
                black_box(i);
            })
        })
    });
    c.bench_function("fork_join/two 12 µs jobs, one thread", |b| {
        b.iter(|| (work(black_box(1)), work(black_box(2))))
    });
    c.bench_function("fork_join/two 12 µs jobs, both()", |b| {
        b.iter(|| both(Some(&pool), || work(black_box(1)), || work(black_box(2))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
