// One invocation per agent: up to `params.steps` steps of the discrete flow per dispatch,
// the same sequence of tests as src/flow.rs `run_agent_with`. An agent that is still moving
// at the end of the dispatch counts itself in `live`. One entry for both dimensions: the
// module's dimension file defines `AgentState` (src/shaders.rs).

struct AdvanceParams {
    count: u32,
    steps: u32,
    row_width: u32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: AdvanceParams;
@group(0) @binding(4) var<storage, read_write> agents: array<AgentState>;
@group(0) @binding(5) var<storage, read_write> live: atomic<u32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    // Dispatches wider than the per-dimension limit are laid out in rows.
    let i = gid.x + gid.y * params.row_width;
    if i >= params.count {
        return;
    }
    var s = agents[i];
    if s.outcome != OUTCOME_LIVE {
        return;
    }
    let w = worlds[s.world];
    let job = jobs[s.job];
    var stall = StallState(s.anchor, s.quiet_windows);
    let tol = tolerance(job.tol);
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
        if at_known_equilibrium(s.pos, s.job, tol) {
            s.outcome = OUTCOME_STALLED;
            break;
        }
        if s.steps == job.max_steps {
            s.outcome = OUTCOME_STEP_LIMIT;
            break;
        }
        if job.stall != 0u {
            stall = stall_update(stall, s.steps, s.pos, job.eta);
            if stall.quiet_windows >= STALL_WINDOWS {
                s.outcome = OUTCOME_STALLED;
                break;
            }
        }
        s.pos = normalized_step(s.pos, f.h, eps_over_p(job.eps, f.inv_p), job.eta);
        s.steps = s.steps + 1u;
    }
    s.anchor = stall.anchor;
    s.quiet_windows = stall.quiet_windows;
    agents[i] = s;
    if s.outcome == OUTCOME_LIVE {
        atomicAdd(&live, 1u);
    }
}
