//! `navfield bench --peak`: the machine's measured arithmetic peak, from a loop of fused
//! multiply-adds on independent registers on every thread (the hardware's best case, which
//! no real kernel reaches: it has no loads, no divisions and no dependencies).

use std::time::Instant;

use rayon::prelude::*;

/// Independent accumulators: enough to cover the FMA latency on two FMA ports.
const CHAINS: usize = 12;

/// `iters` rounds of one FMA on each of `CHAINS` registers of `lanes` f64; returns a sum so
/// the work stays. Intrinsics here, not the kernel's lane arrays: this loop measures the
/// hardware and must compile to exactly FMAs on registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn fma_loop_avx512(iters: u64, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let (va, vb) = (_mm512_set1_pd(a), _mm512_set1_pd(b));
    let mut acc = [_mm512_setzero_pd(); CHAINS];
    for (k, v) in acc.iter_mut().enumerate() {
        *v = _mm512_set1_pd(k as f64);
    }
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm512_fmadd_pd(*v, va, vb);
        }
    }
    acc.iter().map(|&v| _mm512_reduce_add_pd(v)).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_loop_avx2(iters: u64, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let (va, vb) = (_mm256_set1_pd(a), _mm256_set1_pd(b));
    let mut acc = [_mm256_setzero_pd(); CHAINS];
    for (k, v) in acc.iter_mut().enumerate() {
        *v = _mm256_set1_pd(k as f64);
    }
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm256_fmadd_pd(*v, va, vb);
        }
    }
    let mut out = [0.0; 4];
    for v in acc {
        let mut lanes = [0.0; 4];
        // SAFETY: `lanes` holds four f64.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), v) };
        for l in 0..4 {
            out[l] += lanes[l];
        }
    }
    out.iter().sum()
}

type FmaLoop = fn(u64, f64, f64) -> f64;

/// The widest FMA loop this machine runs, its name and its f64 lanes; `None` without
/// hardware FMA.
fn pick() -> Option<(&'static str, usize, FmaLoop)> {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY (both): the features were detected at run time.
        if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma") {
            return Some(("avx512 fma", 8, |n, a, b| unsafe { fma_loop_avx512(n, a, b) }));
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return Some(("avx2 fma", 4, |n, a, b| unsafe { fma_loop_avx2(n, a, b) }));
        }
    }
    None
}

/// Measured flop/s (an FMA counts two) on `threads` threads, best of five runs of about
/// 0.2 s each, with the instruction set used.
pub fn measure(threads: usize) -> Option<(f64, &'static str)> {
    let (name, lanes, f) = pick()?;
    let iters = 20_000_000u64;
    let flops = (iters * (CHAINS * lanes) as u64 * 2 * threads as u64) as f64;
    let best = (0..5)
        .map(|_| {
            let started = Instant::now();
            let sum: f64 = (0..threads)
                .into_par_iter()
                .map(|i| f(iters, std::hint::black_box(0.999_999_9), std::hint::black_box(1e-9 * i as f64)))
                .sum();
            std::hint::black_box(sum);
            started.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    Some((flops / best, name))
}
