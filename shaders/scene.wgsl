// The scene buffers every entry module reads, at the bindings src/engine/gpu binds them to
// (after each module's own parameters at binding 0): worlds, their obstacles (which the
// functions of field.wgsl index) and jobs.

@group(0) @binding(1) var<storage, read> worlds: array<World>;
@group(0) @binding(2) var<storage, read> obstacles: array<Obstacle>;
@group(0) @binding(3) var<storage, read> jobs: array<Job>;
