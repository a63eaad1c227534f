//! navfield's tests in one binary: the library's reference math and the command line.

mod architecture;
mod batched_search;
mod check_command;
mod cli;
mod common;
mod continuation;
mod contract;
mod critical_k;
mod curves;
mod determinism;
mod docs;
mod edges;
mod ends;
mod entropy;
mod equilibria;
mod equilibria_edges;
mod eval;
mod extremes;
mod field;
mod figures;
mod flow;
mod generator;
mod geometry;
#[cfg(feature = "gpu")]
mod gpu;
#[cfg(feature = "gpu")]
mod gpu_f64;
mod inputs;
mod lanes;
mod manifests;
mod pictures;
mod plots;
mod print;
mod refine;
mod robustness;
mod scales;
mod serve;
mod shaders;
mod stops;
mod sweep;
mod tiles;
mod trust;
mod worlds;
