//! The fast CPU kernel: agents in struct-of-arrays lanes of `W` f64, chunks of a batch in
//! parallel with rayon, the kernel compiled for the widest instruction set the machine has
//! (chosen at run time, so one binary serves every x86-64 machine).
//!
//! Results equal `flow::run_agent`'s bit for bit on every instruction set: each lane does the
//! oracle's IEEE operations in the oracle's order, and nothing is fused or reassociated.

pub mod jacobian;
mod kernel;
mod lane_world;
mod lanes;

use rayon::prelude::*;

use super::Batch;
use crate::error::{Error, Result};
use navfield_math::field::FieldKind;
use navfield_math::flow::AgentResult;

pub use jacobian::{HJacobian, JacobianLanes};
pub use lanes::W as LANES;

/// The instruction set the kernel is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 AVX-512 (two zmm registers per vector of lanes).
    Avx512,
    /// x86-64 AVX2 (four ymm registers).
    Avx2,
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
}

impl Isa {
    /// A short name for reports and backend names (`avx512`, `avx2`, `baseline`).
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Baseline => "baseline",
        }
    }

    /// Whether this machine can run it.
    pub fn available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            Isa::Baseline => true,
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest one this machine runs.
    pub fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2].into_iter().find(|i| i.available()).unwrap_or(Isa::Baseline)
    }
}

/// Agents per chunk: a few per lane, so that rayon can balance agents that run to the step
/// limit against agents that stop early, while a lane rarely waits for an empty queue.
const CHUNK: usize = 16 * LANES;

/// Runs every agent of `batch` to its outcome on the current rayon pool; one result per
/// agent, in the batch's order, independent of the number of threads.
pub fn run_batch(batch: &Batch, isa: Isa) -> Result<Vec<AgentResult>> {
    if !isa.available() {
        return Err(Error::Input(format!("this machine cannot run the {} kernel", isa.name())));
    }
    // Lanes of a chunk share the obstacle count and the field's form; worlds, parameters,
    // equilibria to stop at (a scalar test, at stall checkpoints) and starts may differ lane
    // by lane.
    let key = |i: &u32| {
        let a = &batch.agents()[*i as usize];
        let field = &batch.jobs()[a.job as usize].field;
        (
            batch.scenes()[a.scene as usize].obstacles.len(),
            field.kind == FieldKind::Navigation,
            field.outer_barrier,
        )
    };
    let mut order: Vec<u32> = (0..batch.agents().len() as u32).collect();
    order.sort_by_key(key);
    let chunks: Vec<&[u32]> = order.chunk_by(|a, b| key(a) == key(b)).flat_map(|g| g.chunks(CHUNK)).collect();
    let done: Vec<Vec<AgentResult>> = chunks.par_iter().map(|c| run_chunk(batch, c, isa)).collect();
    let mut results = vec![None; order.len()];
    for (&i, r) in order.iter().zip(done.into_iter().flatten()) {
        results[i as usize] = Some(r);
    }
    Ok(results.into_iter().map(|r| r.expect("every agent is in one chunk")).collect())
}

fn run_chunk(batch: &Batch, agents: &[u32], isa: Isa) -> Vec<AgentResult> {
    let field = &batch.jobs()[batch.agents()[agents[0] as usize].job as usize].field;
    let nav = field.kind == FieldKind::Navigation;
    match (batch.dim(), nav, field.outer_barrier) {
        (2, true, true) => compiled_for::<2, true, true>(batch, agents, isa),
        (2, true, false) => compiled_for::<2, true, false>(batch, agents, isa),
        (2, false, true) => compiled_for::<2, false, true>(batch, agents, isa),
        (2, false, false) => compiled_for::<2, false, false>(batch, agents, isa),
        (_, true, true) => compiled_for::<3, true, true>(batch, agents, isa),
        (_, true, false) => compiled_for::<3, true, false>(batch, agents, isa),
        (_, false, true) => compiled_for::<3, false, true>(batch, agents, isa),
        (_, false, false) => compiled_for::<3, false, false>(batch, agents, isa),
    }
}

fn compiled_for<const N: usize, const NAV: bool, const OUTER: bool>(
    batch: &Batch,
    agents: &[u32],
    isa: Isa,
) -> Vec<AgentResult> {
    match isa {
        // SAFETY: `run_batch` checked at run time that the machine has the features.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { x86::avx512::<N, NAV, OUTER>(batch, agents) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { x86::avx2::<N, NAV, OUTER>(batch, agents) },
        _ => kernel::run_chunk::<N, NAV, OUTER>(batch, agents),
    }
}

/// The kernel inlined into functions compiled with wider instruction sets. FMA is not among
/// the features, and LLVM never contracts a multiply and an add that Rust wrote apart.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::kernel::run_chunk;
    use crate::Batch;
    use navfield_math::flow::AgentResult;

    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    pub fn avx512<const N: usize, const NAV: bool, const OUTER: bool>(
        batch: &Batch,
        agents: &[u32],
    ) -> Vec<AgentResult> {
        run_chunk::<N, NAV, OUTER>(batch, agents)
    }

    #[target_feature(enable = "avx2")]
    pub fn avx2<const N: usize, const NAV: bool, const OUTER: bool>(
        batch: &Batch,
        agents: &[u32],
    ) -> Vec<AgentResult> {
        run_chunk::<N, NAV, OUTER>(batch, agents)
    }
}
