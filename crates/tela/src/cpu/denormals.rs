//! Flush-to-zero and denormals-are-zero on the threads that step a cloth.
//!
//! Far from a contact, accelerations, velocity low parts and RK4 sums decay
//! toward zero and reach the subnormal range (below 1.2e-38 in f32). On Intel
//! cores every operation on a subnormal takes a microcode assist, which made a
//! 128 x 128 step 3-4x slower than its share of a 32 x 32 one, and varied from
//! run to run (AMD Zen hides most of it). Such values are noise: far below the
//! resolution of the two-float state they are added to. So every thread that
//! steps a cloth flushes them: the backend's own rayon pool sets the mode in
//! its start handler, and all stepping runs inside that pool (the caller's own
//! float environment is never changed). Every thread of a step runs in the
//! same mode, so serial and parallel runs stay bit for bit equal.
//!
//! x86-64: MXCSR's FTZ (bit 15) and DAZ (bit 6). aarch64: FPCR's FZ (bit 24).
//! Elsewhere: nothing is changed.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Sets flush-to-zero and denormals-are-zero on the calling thread.
pub fn flush_subnormals_on_this_thread() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: stmxcsr/ldmxcsr read and write the SSE control register of this
    // thread only; setting FTZ and DAZ changes rounding of subnormals, nothing else.
    unsafe {
        let mut csr: u32 = 0;
        std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
        csr |= (1 << 15) | (1 << 6);
        std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
    }
    #[cfg(target_arch = "aarch64")]
    // SAFETY: FPCR is per thread; FZ flushes subnormal inputs and outputs to zero.
    unsafe {
        let mut fpcr: u64;
        std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack));
        fpcr |= 1 << 24;
        std::arch::asm!("msr fpcr, {}", in(reg) fpcr, options(nomem, nostack));
    }
}

/// Whether the calling thread flushes subnormals.
pub fn flushes_subnormals() -> bool {
    // The smallest normal f32 halved is subnormal: with FTZ the product flushes to 0.
    let tiny = std::hint::black_box(f32::MIN_POSITIVE);
    std::hint::black_box(tiny * 0.5) == 0.0
}

/// The pool CPU backends with `threads` workers step in (0: one per core),
/// each worker flushing subnormals. Pools are made once per size and shared.
pub fn pool(threads: usize) -> Arc<rayon::ThreadPool> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let threads = if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
    let mut pools = POOLS.get_or_init(Default::default).lock().unwrap_or_else(|p| p.into_inner());
    pools
        .entry(threads)
        .or_insert_with(|| {
            Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|k| format!("tela-cpu-{k}"))
                    .start_handler(|_| flush_subnormals_on_this_thread())
                    .build()
                    .expect("the CPU backend's thread pool starts"),
            )
        })
        .clone()
}
