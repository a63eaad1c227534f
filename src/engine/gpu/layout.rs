//! The `#[repr(C)]` twins of the WGSL structs, member for member with explicit padding.
//! A test checks every offset and size against naga's layout of the shaders.

use bytemuck::{Pod, Zeroable};

use crate::engine::Job as HostJob;
use crate::field::{FieldKind, ObstacleData, Scene};

fn v3(v: &[f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Obstacle {
    pub center: [f32; 3],
    pub r2: f32,
    pub a0: [f32; 3],
    pub _pad0: f32,
    pub a1: [f32; 3],
    pub _pad1: f32,
    pub a2: [f32; 3],
    pub _pad2: f32,
}

impl Obstacle {
    pub fn new(o: &ObstacleData) -> Self {
        Obstacle {
            center: v3(&o.center),
            r2: o.r2 as f32,
            a0: v3(&o.a[0]),
            a1: v3(&o.a[1]),
            a2: v3(&o.a[2]),
            ..Default::default()
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct World {
    pub center0: [f32; 3],
    pub radius0_sq: f32,
    pub target_pos: [f32; 3],
    pub obstacle_start: u32,
    pub q0: [f32; 3],
    pub obstacle_count: u32,
    pub q1: [f32; 3],
    pub _pad0: u32,
    pub q2: [f32; 3],
    pub _pad1: u32,
}

impl World {
    pub fn new(s: &Scene, obstacle_start: u32) -> Self {
        World {
            center0: v3(&s.center0),
            radius0_sq: s.radius0_sq as f32,
            target_pos: v3(&s.target),
            obstacle_start,
            q0: v3(&s.q[0]),
            obstacle_count: s.obstacles.len() as u32,
            q1: v3(&s.q[1]),
            q2: v3(&s.q[2]),
            ..Default::default()
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Job {
    pub k: f32,
    pub eta: f32,
    pub eps: f32,
    pub tol: f32,
    pub max_steps: u32,
    pub kind: u32,
    pub outer_barrier: u32,
    pub stall: u32,
}

impl Job {
    pub fn new(j: &HostJob) -> Self {
        Job {
            k: j.field.k as f32,
            eta: j.flow.eta as f32,
            eps: j.flow.eps as f32,
            // A tol below f32's normal range would round to 0 or a subnormal (which GPUs
            // may flush to 0), and no agent would ever converge; the smallest normal one
            // still asks for |x - x*| = 0 of normal differences. One above it stays finite.
            tol: (j.flow.tol as f32).clamp(f32::MIN_POSITIVE, f32::MAX),
            max_steps: j.flow.max_steps,
            kind: match j.field.kind {
                FieldKind::Navigation => crate::consts::FIELD_NAVIGATION,
                FieldKind::Corrected => crate::consts::FIELD_CORRECTED,
            },
            outer_barrier: u32::from(j.field.outer_barrier),
            stall: u32::from(j.flow.stall),
        }
    }
}

/// A job's known equilibria to stop at: `count` points of the points buffer from `start`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StopRange {
    pub start: u32,
    pub count: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FieldSample {
    pub direction: [f32; 3],
    pub log_norm: f32,
    pub log_phi: f32,
    pub free: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AdvanceParams {
    pub count: u32,
    pub steps: u32,
    pub row_width: u32,
    pub _pad0: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AgentState {
    pub pos: [f32; 3],
    pub steps: u32,
    pub anchor: [f32; 3],
    pub quiet_windows: u32,
    pub world: u32,
    pub job: u32,
    pub outcome: u32,
    pub obstacle: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RasterParams {
    pub origin: [f32; 3],
    pub width: u32,
    pub u_min: f32,
    pub u_max: f32,
    pub v_min: f32,
    pub v_max: f32,
    pub height: u32,
    pub axis_u: u32,
    pub axis_v: u32,
    pub count: u32,
    pub row_width: u32,
    pub world: u32,
    pub first: u32,
    pub _pad0: u32,
}
