//! Criterion benchmark: steps on settled packings (2D alpha 1, 2D alpha 9.5, 3D alpha 1.4).
use bimix::bench::{bench_scene, settled};
use bimix::dim::{D2, D3};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn engine(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    let s2 = bench_scene(2, 1.0, 10_000).expect("bench scene");
    let mut sim2 = settled::<D2>(&s2).expect("settle 2D");
    g.throughput(Throughput::Elements(sim2.particles.len() as u64 * 100));
    g.bench_function("2d_alpha1_10k_x100", |b| b.iter(|| sim2.run(100).unwrap()));
    let s9 = bench_scene(2, 9.5, 10_000).expect("bench scene");
    let mut sim9 = settled::<D2>(&s9).expect("settle 2D alpha 9.5");
    g.throughput(Throughput::Elements(sim9.particles.len() as u64 * 100));
    g.bench_function("2d_alpha9.5_10k_x100", |b| b.iter(|| sim9.run(100).unwrap()));
    let s3 = bench_scene(3, 1.4, 10_000).expect("bench scene");
    let mut sim3 = settled::<D3>(&s3).expect("settle 3D");
    g.throughput(Throughput::Elements(sim3.particles.len() as u64 * 100));
    g.bench_function("3d_alpha1.4_10k_x100", |b| b.iter(|| sim3.run(100).unwrap()));
    g.finish();
}

criterion_group!(benches, engine);
criterion_main!(benches);
