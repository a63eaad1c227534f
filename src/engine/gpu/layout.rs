//! The `#[repr(C)]` twins of the WGSL structs, member for member with explicit padding.
//! A test checks every offset and size against naga's layout of the shaders. The records
//! of `shaders/dim3.wgsl` end in 3, those of `shaders/dim2.wgsl` in 2. Positions are
//! relative to the world's target, taken in f64 before rounding to f32 (`relative`).

use bytemuck::{Pod, Zeroable};

use crate::consts::{NO_OBSTACLE, OUTCOME_LIVE};
use crate::engine::Job as HostJob;
use crate::field::{FieldKind, ObstacleData, Scene};
use crate::shaders::Dimension;

fn v3(v: &[f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn v2(v: &[f64; 3]) -> [f32; 2] {
    [v[0] as f32, v[1] as f32]
}

/// `v - target`, in f64: the coordinates the shaders work in.
pub fn relative(v: &[f64; 3], target: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|d| v[d] - target[d])
}

/// A symmetric 3x3 matrix by rows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Sym3 {
    pub r0: [f32; 3],
    pub _pad0: f32,
    pub r1: [f32; 3],
    pub _pad1: f32,
    pub r2: [f32; 3],
    pub _pad2: f32,
}

impl Sym3 {
    /// `scale m`; the shaders take `A / 2` with `scale` 0.5, exact in binary.
    fn new(m: &[[f64; 3]; 3], scale: f64) -> Self {
        let row = |r: &[f64; 3]| v3(&r.map(|v| v * scale));
        Sym3 { r0: row(&m[0]), r1: row(&m[1]), r2: row(&m[2]), ..Default::default() }
    }
}

/// A symmetric 2x2 matrix by its three distinct entries.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Sym2 {
    pub xx: f32,
    pub xy: f32,
    pub yy: f32,
}

impl Sym2 {
    /// `scale m`, as `Sym3::new`.
    fn new(m: &[[f64; 3]; 3], scale: f64) -> Self {
        Sym2 { xx: (m[0][0] * scale) as f32, xy: (m[0][1] * scale) as f32, yy: (m[1][1] * scale) as f32 }
    }
}

/// An obstacle with the 1/2 of `beta_i` folded in: `a = A / 2`, `r2 = r^2 / 2`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Obstacle3 {
    pub center: [f32; 3],
    pub r2: f32,
    pub a: Sym3,
}

impl Obstacle3 {
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle3 {
            center: v3(&relative(&o.center, target)),
            r2: (0.5 * o.r2) as f32,
            a: Sym3::new(&o.a, 0.5),
        }
    }
}

/// The 2-D obstacle record, as `Obstacle3`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Obstacle2 {
    pub center: [f32; 2],
    pub a: Sym2,
    pub r2: f32,
}

impl Obstacle2 {
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle2 {
            center: v2(&relative(&o.center, target)),
            a: Sym2::new(&o.a, 0.5),
            r2: (0.5 * o.r2) as f32,
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct World3 {
    pub center0: [f32; 3],
    pub radius0_sq: f32,
    pub q: Sym3,
    pub obstacle_start: u32,
    pub obstacle_count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl World3 {
    pub fn new(s: &Scene, obstacle_start: u32) -> Self {
        World3 {
            center0: v3(&relative(&s.center0, &s.target)),
            radius0_sq: s.radius0_sq as f32,
            obstacle_start,
            q: Sym3::new(&s.q, 1.0),
            obstacle_count: s.obstacles.len() as u32,
            ..Default::default()
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct World2 {
    pub center0: [f32; 2],
    pub q: Sym2,
    pub radius0_sq: f32,
    pub obstacle_start: u32,
    pub obstacle_count: u32,
}

impl World2 {
    pub fn new(s: &Scene, obstacle_start: u32) -> Self {
        World2 {
            center0: v2(&relative(&s.center0, &s.target)),
            q: Sym2::new(&s.q, 1.0),
            radius0_sq: s.radius0_sq as f32,
            obstacle_start,
            obstacle_count: s.obstacles.len() as u32,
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
pub struct AgentState3 {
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
pub struct AgentState2 {
    pub pos: [f32; 2],
    pub anchor: [f32; 2],
    pub steps: u32,
    pub quiet_windows: u32,
    pub world: u32,
    pub job: u32,
    pub outcome: u32,
    pub obstacle: u32,
}

/// What the backend needs of one dimension's records: the scene's world and obstacle
/// records, and an agent's state from its start and back to a position.
pub trait Records {
    /// Which dimension file the advance module for these records takes.
    const DIMENSION: Dimension;
    type World: Pod;
    type Obstacle: Pod;
    type Agent: Pod + AgentRecord;
    fn world(s: &Scene, obstacle_start: u32) -> Self::World;
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Self::Obstacle;
}

/// An agent's state as the advance shader keeps it.
pub trait AgentRecord: Copy {
    /// A live agent at `start` (relative to the target, padded to 3-D) in world `world`
    /// running job `job`.
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self;
    /// The position relative to the target, padded to 3-D.
    fn position(&self) -> [f64; 3];
    fn steps(&self) -> u32;
    fn world(&self) -> u32;
    fn outcome(&self) -> u32;
    fn obstacle(&self) -> u32;
}

pub struct Dim3;
pub struct Dim2;

impl Records for Dim3 {
    const DIMENSION: Dimension = Dimension::Three;
    type World = World3;
    type Obstacle = Obstacle3;
    type Agent = AgentState3;
    fn world(s: &Scene, obstacle_start: u32) -> World3 {
        World3::new(s, obstacle_start)
    }
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Obstacle3 {
        Obstacle3::new(o, target)
    }
}

impl Records for Dim2 {
    const DIMENSION: Dimension = Dimension::Two;
    type World = World2;
    type Obstacle = Obstacle2;
    type Agent = AgentState2;
    fn world(s: &Scene, obstacle_start: u32) -> World2 {
        World2::new(s, obstacle_start)
    }
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Obstacle2 {
        Obstacle2::new(o, target)
    }
}

impl AgentRecord for AgentState3 {
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self {
        let pos = v3(start);
        AgentState3 {
            pos,
            steps: 0,
            anchor: pos,
            quiet_windows: 0,
            world,
            job,
            outcome: OUTCOME_LIVE,
            obstacle: NO_OBSTACLE,
        }
    }
    fn position(&self) -> [f64; 3] {
        self.pos.map(f64::from)
    }
    fn steps(&self) -> u32 {
        self.steps
    }
    fn world(&self) -> u32 {
        self.world
    }
    fn outcome(&self) -> u32 {
        self.outcome
    }
    fn obstacle(&self) -> u32 {
        self.obstacle
    }
}

impl AgentRecord for AgentState2 {
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self {
        let pos = v2(start);
        AgentState2 {
            pos,
            anchor: pos,
            steps: 0,
            quiet_windows: 0,
            world,
            job,
            outcome: OUTCOME_LIVE,
            obstacle: NO_OBSTACLE,
        }
    }
    fn position(&self) -> [f64; 3] {
        [f64::from(self.pos[0]), f64::from(self.pos[1]), 0.0]
    }
    fn steps(&self) -> u32 {
        self.steps
    }
    fn world(&self) -> u32 {
        self.world
    }
    fn outcome(&self) -> u32 {
        self.outcome
    }
    fn obstacle(&self) -> u32 {
        self.obstacle
    }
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
