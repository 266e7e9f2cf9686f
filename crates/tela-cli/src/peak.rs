//! The floating-point bound that `tela bench` compares the spring kernel
//! with: measured, not computed from a clock that a VM or turbo makes
//! uncertain. Each thread runs 12 independent chains `x = x a + b` of f32
//! vectors at the SIMD level (FMA on avx2 and avx512; on sse2 a multiply and
//! an add, as the level has no FMA), enough chains to hide the latency on
//! both FMA ports, in short batches for a fixed time; each thread's rate is
//! that of its fastest batch (a batch the shared machine did not interrupt),
//! and the bound is the flops of all threads together (2 per lane per FMA).

use std::time::{Duration, Instant};

use tela::SimdLevel;

/// Independent chains per thread: latency 4 x 2 ports, with margin.
const CHAINS: usize = 12;
/// Iterations of one timed batch (about 0.1 ms).
const BATCH: u64 = 20_000;

/// Measured f32 flop/s of `threads` threads at `level` for about `time`
/// (None where this build has no kernel for the level).
pub fn fma_bound(level: SimdLevel, threads: usize, time: Duration) -> Option<f64> {
    let per_iter = flops_per_iteration(level)?;
    let rates: Vec<f64> = std::thread::scope(|s| {
        let run = || {
            let t = Instant::now();
            let mut best = 0.0f64;
            while t.elapsed() < time {
                let b = Instant::now();
                chains(level, BATCH);
                best = best.max(BATCH as f64 / b.elapsed().as_secs_f64().max(1e-9));
            }
            best
        };
        let handles: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(run)).collect();
        handles.into_iter().map(|h| h.join().expect("peak thread")).collect()
    });
    Some(rates.iter().sum::<f64>() * per_iter)
}

fn flops_per_iteration(level: SimdLevel) -> Option<f64> {
    let lanes = match level {
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Sse2 => 4,
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Avx2 => 8,
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Avx512 => 16,
        _ => return None,
    };
    Some((CHAINS * lanes * 2) as f64)
}

/// `iters` iterations of the chains at `level`.
fn chains(level: SimdLevel, iters: u64) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `tela bench` only measures a level that `SimdLevel::choose` found on this CPU.
    unsafe {
        match level {
            SimdLevel::Sse2 => x86::sse2(iters),
            SimdLevel::Avx2 => x86::avx2(iters),
            SimdLevel::Avx512 => x86::avx512(iters),
            SimdLevel::Neon => {}
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (level, iters);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::CHAINS;
    use std::arch::x86_64::*;
    use std::hint::black_box;

    // a slightly below 1 and b small: the chains stay near 1, never subnormal or infinite; the inputs
    // pass through black_box, or LLVM folds the fixed point and drops the loop.
    const A: f32 = 0.999_999;
    const B: f32 = 1e-6;

    #[target_feature(enable = "sse2")]
    pub unsafe fn sse2(iters: u64) {
        let (a, b) = black_box((_mm_set1_ps(A), _mm_set1_ps(B)));
        let mut x = black_box([_mm_set1_ps(1.0); CHAINS]);
        for _ in 0..iters {
            for c in &mut x {
                *c = _mm_add_ps(_mm_mul_ps(*c, a), b);
            }
        }
        black_box(x);
    }

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn avx2(iters: u64) {
        let (a, b) = black_box((_mm256_set1_ps(A), _mm256_set1_ps(B)));
        let mut x = black_box([_mm256_set1_ps(1.0); CHAINS]);
        for _ in 0..iters {
            for c in &mut x {
                *c = _mm256_fmadd_ps(*c, a, b);
            }
        }
        black_box(x);
    }

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn avx512(iters: u64) {
        let (a, b) = black_box((_mm512_set1_ps(A), _mm512_set1_ps(B)));
        let mut x = black_box([_mm512_set1_ps(1.0); CHAINS]);
        for _ in 0..iters {
            for c in &mut x {
                *c = _mm512_fmadd_ps(*c, a, b);
            }
        }
        black_box(x);
    }
}
