// The scene buffers every entry module reads, at the bindings crates/engine/src/gpu binds them to
// (after each module's own parameters at binding 0): worlds, their obstacles (which the
// functions of field.wgsl index; declared at binding 2 ahead of this file, by crates/engine/src/shaders.rs,
// as a storage or a uniform array) and jobs; and, read by `advance` alone, each job's known
// equilibria to stop at (`at_known_equilibrium`), a range of `stop_points` per job. Then the
// pipeline's specialization.

@group(0) @binding(1) var<storage, read> worlds: array<World>;
@group(0) @binding(3) var<storage, read> jobs: array<Job>;
@group(0) @binding(6) var<storage, read> stop_ranges: array<StopRange>;
@group(0) @binding(7) var<storage, read> stop_points: array<Vec>;

// A job's field kind, outer barrier and stall detection, or the pipeline's where it is
// specialized: crates/engine/src/gpu builds the advance pipeline for a batch whose jobs agree on one
// of them with that override (the prelude's SPECIAL_*) set, so that the test folds to a
// constant and the branches on it vanish; SPECIAL_ANY, the default, reads the job's own.
fn field_kind(job: Job) -> u32 {
    if SPECIAL_KIND != SPECIAL_ANY {
        return SPECIAL_KIND;
    }
    return job.kind;
}

fn has_outer_barrier(job: Job) -> bool {
    if SPECIAL_OUTER_BARRIER != SPECIAL_ANY {
        return SPECIAL_OUTER_BARRIER != 0u;
    }
    return job.outer_barrier != 0u;
}

fn detects_stalls(job: Job) -> bool {
    if SPECIAL_STALL != SPECIAL_ANY {
        return SPECIAL_STALL != 0u;
    }
    return job.stall != 0u;
}

// Where the obstacles of world `w` lie in `obstacles`, (start, count); for a pipeline
// specialized to a batch of one world, (0, SPECIAL_OBSTACLES): constant bounds, so that the
// obstacle loops can be unrolled and every obstacle read is at a constant index.
fn obstacle_range(w: World) -> vec2<u32> {
    if SPECIAL_OBSTACLES != SPECIAL_ANY {
        return vec2<u32>(0u, SPECIAL_OBSTACLES);
    }
    return vec2<u32>(w.obstacle_start, w.obstacle_count);
}
