//! The CPU sweep's phases timed one at a time (forces, gather, update,
//! collide) on paper-static at 32 x 32 and 256 x 256, in f32, at the SIMD
//! level the CPU runs: `cargo bench -p tela --bench phases`. Each sample is
//! one phase over the whole cloth on one thread, after 20 frames (the cloth
//! in contact). `TELA_SIMD=sse2` (or avx2) times a lower level.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use tela::{scene_colliders, Backend, CpuBackend, CpuOptions, Phase, Scene};

fn backend_in_contact(n: i64) -> CpuBackend<f32> {
    let mut s = Scene::load("paper-static").expect("preset");
    s.cloth.nx = n;
    s.cloth.ny = n;
    s.solver.substeps = 10;
    // Just above the sphere, so that the collide phase has contacts to resolve.
    s.cloth.origin_m[1] = 0.8012;
    let s = Scene::parse(&s.to_toml(), "bench", "bench").expect("valid");
    let fabric = tela::Fabric::from_scene(&s);
    let mut colliders = scene_colliders(&s, fabric.structural_rest_m());
    let mut cpu = CpuBackend::<f32>::new(&s, CpuOptions::default());
    let frame_s = s.solver.dt_s * s.substeps() as f64;
    for f in 1..=20 {
        let frames: Vec<_> = colliders.iter().map(|c| c.frame(f as f64 * frame_s)).collect();
        cpu.step_frame(&frames).expect("frame");
        colliders.iter_mut().for_each(|c| c.finish_frame(f as f64 * frame_s));
    }
    cpu
}

fn phases(c: &mut Criterion) {
    // As the backend's own threads do: no subnormal stalls in the timings.
    tela::flush_subnormals_on_this_thread();
    let mut group = c.benchmark_group("sweep phase");
    for n in [32, 256] {
        let mut cpu = backend_in_contact(n);
        let saved = cpu.read_points().expect("state");
        for phase in Phase::ALL {
            group.bench_with_input(BenchmarkId::new(phase.name(), format!("{n}x{n}")), &phase, |b, &p| {
                b.iter(|| cpu.time_phase(p));
            });
            cpu.write_points(&saved).expect("state");
        }
    }
    group.finish();
}

criterion_group!(benches, phases);
criterion_main!(benches);
