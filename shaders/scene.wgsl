// The scene buffers every entry module reads, at the bindings src/engine/gpu binds them to
// (after each module's own parameters at binding 0): worlds, their obstacles (which the
// functions of field.wgsl index) and jobs; and, read by `advance` alone, each job's known
// equilibria to stop at (`at_known_equilibrium`), a range of `stop_points` per job.

@group(0) @binding(1) var<storage, read> worlds: array<World>;
@group(0) @binding(2) var<storage, read> obstacles: array<Obstacle>;
@group(0) @binding(3) var<storage, read> jobs: array<Job>;
@group(0) @binding(6) var<storage, read> stop_ranges: array<StopRange>;
@group(0) @binding(7) var<storage, read> stop_points: array<Vec>;
