// One invocation per agent: up to `params.steps` steps of the discrete flow per dispatch,
// the same sequence of tests as crates/math/src/flow.rs `run_agent_with`. One entry for both
// dimensions: the module's dimension file defines `AgentState` (crates/engine/src/shaders.rs).
//
// Compaction happens here, on the GPU: a dispatch reads the moving agents from `agents`
// and writes those still moving, packed, to `next_agents` (the host swaps the two for the
// next dispatch), each with its index in the tile; an agent that ends writes its final
// state to `finals` at that index, read back once when the tile is done. `live` counts the
// agents still moving and hands out their places, one atomic per workgroup.

struct AdvanceParams {
    count: u32,
    steps: u32,
    row_width: u32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: AdvanceParams;
@group(0) @binding(4) var<storage, read> agents: array<AgentState>;
@group(0) @binding(5) var<storage, read_write> live: atomic<u32>;
@group(0) @binding(8) var<storage, read> ids: array<u32>;
@group(0) @binding(9) var<storage, read_write> next_agents: array<AgentState>;
@group(0) @binding(10) var<storage, read_write> next_ids: array<u32>;
@group(0) @binding(11) var<storage, read_write> finals: array<AgentState>;

var<workgroup> group_live: atomic<u32>;
var<workgroup> group_base: u32;

// Up to `params.steps` steps of one agent.
fn advance_agent(start: AgentState) -> AgentState {
    var s = start;
    let w = worlds[s.world];
    let job = jobs[s.job];
    var stall = StallState(s.anchor, s.quiet_windows);
    let tol = tolerance(job.tol);
    let stops = stop_ranges[s.job];
    let stop_tol = stop_tolerance(job);
    if s.steps == 0u && !in_free_space(s.pos, w) {
        s.outcome = OUTCOME_INVALID_START;
    }
    for (var n = 0u; n < params.steps && s.outcome == OUTCOME_LIVE; n++) {
        // One evaluation of every barrier per step, for the outcome test and the step alike.
        let f = field_h(s.pos, w, job);
        let o = outcome_at(s.pos, w, tol, f);
        if o.x != OUTCOME_LIVE {
            s.outcome = o.x;
            s.obstacle = o.y;
            break;
        }
        if s.steps == job.max_steps {
            s.outcome = OUTCOME_STEP_LIMIT;
            break;
        }
        if detects_stalls(job) {
            stall = stall_update(stall, s.steps, s.pos, job.eta);
            if stall.quiet_windows >= STALL_WINDOWS {
                s.outcome = OUTCOME_STALLED;
                break;
            }
            if stops.count > 0u && may_stop(stall.quiet_windows, s.steps, job.max_steps)
                && at_known_equilibrium(s.pos, stops, stop_tol) {
                s.outcome = OUTCOME_STALLED;
                break;
            }
        }
        s.pos = normalized_step(s.pos, f.h, eps_over_p(job.eps, f.inv_p), job.eta);
        s.steps = s.steps + 1u;
    }
    s.anchor = stall.anchor;
    s.quiet_windows = stall.quiet_windows;
    return s;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    // Dispatches wider than the per-dimension limit are laid out in rows. No early return:
    // the barriers below need every invocation of the workgroup.
    let i = gid.x + gid.y * params.row_width;
    var s: AgentState;
    var moving = false;
    var place = 0u;
    if i < params.count {
        s = advance_agent(agents[i]);
        moving = s.outcome == OUTCOME_LIVE;
        if moving {
            place = atomicAdd(&group_live, 1u);
        } else {
            finals[ids[i]] = s;
        }
    }
    workgroupBarrier();
    if lid == 0u {
        group_base = atomicAdd(&live, atomicLoad(&group_live));
    }
    let base = workgroupUniformLoad(&group_base);
    if moving {
        next_agents[base + place] = s;
        next_ids[base + place] = ids[i];
    }
}
