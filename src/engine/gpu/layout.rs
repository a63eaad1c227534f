//! The `#[repr(C)]` twins of the WGSL structs, member for member with explicit padding.
//! A test checks every offset and size against naga's layout of the shaders, for both
//! precisions. The records of `shaders/dim3.wgsl` end in 3, those of `shaders/dim2.wgsl` in
//! 2; they hold `Real`s, f32 or f64 (`shaders/f32.wgsl`, `shaders/f64.wgsl`). Positions are
//! relative to the world's target, taken in f64 before rounding (`relative`).

use std::marker::PhantomData;

use bytemuck::{Pod, Zeroable};

use crate::consts::{NO_OBSTACLE, OUTCOME_LIVE};
use crate::engine::Job as HostJob;
use crate::field::{FieldKind, ObstacleData, Scene};
use crate::shaders::{Dimension, Precision};

/// The scalar of the flow kernels' records: what `Real` is in the WGSL.
pub trait Real: Pod + Default + PartialEq + std::fmt::Debug + Send + Sync {
    const PRECISION: Precision;
    fn of(v: f64) -> Self;
    fn to_f64(self) -> f64;
    /// The job's tol as the kernel takes it.
    fn tol(tol: f64) -> Self;
}

impl Real for f32 {
    const PRECISION: Precision = Precision::F32;
    fn of(v: f64) -> f32 {
        v as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    /// A tol below f32's normal range would round to 0 or a subnormal (which GPUs may flush
    /// to 0), and no agent would ever converge; the smallest normal one still asks for
    /// |x - x*| = 0 of normal differences. One above it stays finite.
    fn tol(tol: f64) -> f32 {
        (tol as f32).clamp(f32::MIN_POSITIVE, f32::MAX)
    }
}

impl Real for f64 {
    const PRECISION: Precision = Precision::F64;
    fn of(v: f64) -> f64 {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
    /// As the CPU path takes it (`flow::tolerance` scales even a subnormal one).
    fn tol(tol: f64) -> f64 {
        tol
    }
}

fn v3<T: Real>(v: &[f64; 3]) -> [T; 3] {
    v.map(T::of)
}

fn v2<T: Real>(v: &[f64; 3]) -> [T; 2] {
    [T::of(v[0]), T::of(v[1])]
}

/// `v - target`, in f64: the coordinates the shaders work in.
pub fn relative(v: &[f64; 3], target: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|d| v[d] - target[d])
}

/// A symmetric 3x3 matrix by rows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym3<T> {
    pub r0: [T; 3],
    pub _pad0: T,
    pub r1: [T; 3],
    pub _pad1: T,
    pub r2: [T; 3],
    pub _pad2: T,
}

impl<T: Real> Sym3<T> {
    /// `scale m`; the shaders take `A / 2` with `scale` 0.5, exact in binary.
    fn new(m: &[[f64; 3]; 3], scale: f64) -> Self {
        let row = |r: &[f64; 3]| v3(&r.map(|v| v * scale));
        Sym3 { r0: row(&m[0]), r1: row(&m[1]), r2: row(&m[2]), ..Default::default() }
    }
}

/// A symmetric 2x2 matrix by its three distinct entries, padded to four (shaders/dim2.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym2<T> {
    pub xx: T,
    pub xy: T,
    pub yy: T,
    pub _pad: T,
}

impl<T: Real> Sym2<T> {
    /// `scale m`, as `Sym3::new`.
    fn new(m: &[[f64; 3]; 3], scale: f64) -> Self {
        Sym2 {
            xx: T::of(m[0][0] * scale),
            xy: T::of(m[0][1] * scale),
            yy: T::of(m[1][1] * scale),
            ..Default::default()
        }
    }
}

/// An obstacle with the 1/2 of `beta_i` folded in: `a = A / 2`, `r2 = r^2 / 2`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Obstacle3<T> {
    pub center: [T; 3],
    pub r2: T,
    pub a: Sym3<T>,
}

impl<T: Real> Obstacle3<T> {
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle3 { center: v3(&relative(&o.center, target)), r2: T::of(0.5 * o.r2), a: Sym3::new(&o.a, 0.5) }
    }
}

/// The 2-D obstacle record, as `Obstacle3`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Obstacle2<T> {
    pub center: [T; 2],
    pub r2: T,
    pub _pad0: T,
    pub a: Sym2<T>,
}

impl<T: Real> Obstacle2<T> {
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle2 {
            center: v2(&relative(&o.center, target)),
            r2: T::of(0.5 * o.r2),
            _pad0: T::default(),
            a: Sym2::new(&o.a, 0.5),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct World3<T> {
    pub center0: [T; 3],
    pub radius0_sq: T,
    pub q: Sym3<T>,
    pub obstacle_start: u32,
    pub obstacle_count: u32,
    pub _pad: [u32; 6],
}

impl<T: Real> World3<T> {
    pub fn new(s: &Scene, obstacle_start: u32) -> Self {
        World3 {
            center0: v3(&relative(&s.center0, &s.target)),
            radius0_sq: T::of(s.radius0_sq),
            obstacle_start,
            q: Sym3::new(&s.q, 1.0),
            obstacle_count: s.obstacles.len() as u32,
            ..Default::default()
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct World2<T> {
    pub center0: [T; 2],
    pub q: Sym2<T>,
    pub radius0_sq: T,
    pub _pad0: T,
    pub obstacle_start: u32,
    pub obstacle_count: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

impl<T: Real> World2<T> {
    pub fn new(s: &Scene, obstacle_start: u32) -> Self {
        World2 {
            center0: v2(&relative(&s.center0, &s.target)),
            q: Sym2::new(&s.q, 1.0),
            radius0_sq: T::of(s.radius0_sq),
            obstacle_start,
            obstacle_count: s.obstacles.len() as u32,
            ..Default::default()
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Job<T> {
    pub k: T,
    pub eta: T,
    pub eps: T,
    pub tol: T,
    pub max_steps: u32,
    pub kind: u32,
    pub outer_barrier: u32,
    pub stall: u32,
}

impl<T: Real> Job<T> {
    pub fn new(j: &HostJob) -> Self {
        Job {
            k: T::of(j.field.k),
            eta: T::of(j.flow.eta),
            eps: T::of(j.flow.eps),
            tol: T::tol(j.flow.tol),
            max_steps: j.flow.max_steps,
            kind: field_kind_code(j.field.kind),
            outer_barrier: u32::from(j.field.outer_barrier),
            stall: u32::from(j.flow.stall),
        }
    }
}

/// A field kind as the shaders see it.
pub fn field_kind_code(kind: FieldKind) -> u32 {
    match kind {
        FieldKind::Navigation => crate::consts::FIELD_NAVIGATION,
        FieldKind::Corrected => crate::consts::FIELD_CORRECTED,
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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentState3<T> {
    pub pos: [T; 3],
    pub _pad0: T,
    pub anchor: [T; 3],
    pub _pad1: T,
    pub steps: u32,
    pub quiet_windows: u32,
    pub world: u32,
    pub job: u32,
    pub outcome: u32,
    pub obstacle: u32,
    pub _pad2: u32,
    pub _pad3: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentState2<T> {
    pub pos: [T; 2],
    pub anchor: [T; 2],
    pub steps: u32,
    pub quiet_windows: u32,
    pub world: u32,
    pub job: u32,
    pub outcome: u32,
    pub obstacle: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Pod for the records of both precisions. bytemuck cannot derive it for a generic struct,
/// since it cannot see whether every instance is free of padding; these are: `repr(C)`,
/// members of `Real`s, `u32`s and arrays of them, with explicit padding members that fill
/// each record to its alignment (tests/navfield/shaders.rs checks that the members' sizes
/// add up to the record's, for f32 and f64, and that naga lays out the WGSL the same).
macro_rules! pod_for_reals {
    ($($t:ident),*) => {$(
        // SAFETY: as above: no padding bytes, and every bit pattern of the members is valid.
        unsafe impl Zeroable for $t<f32> {}
        unsafe impl Pod for $t<f32> {}
        unsafe impl Zeroable for $t<f64> {}
        unsafe impl Pod for $t<f64> {}
    )*};
}

pod_for_reals!(Sym3, Sym2, Obstacle3, Obstacle2, World3, World2, Job, AgentState3, AgentState2);

/// What the backend needs of one dimension's records in one precision: the scene's world
/// and obstacle records, and an agent's state from its start and back to a position.
pub trait Records {
    /// Which dimension file the advance module for these records takes.
    const DIMENSION: Dimension;
    type Real: Real;
    type World: Pod;
    type Obstacle: Pod;
    type Agent: Pod + AgentRecord;
    type Job: Pod;
    fn world(s: &Scene, obstacle_start: u32) -> Self::World;
    fn job(j: &HostJob) -> Self::Job;
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Self::Obstacle;
}

/// An agent's state as the advance shader keeps it.
pub trait AgentRecord: Copy + Send + Sync {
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

/// The 3-D and 2-D records in precision `T`.
pub struct Dim3<T>(PhantomData<T>);
pub struct Dim2<T>(PhantomData<T>);

impl<T: Real> Records for Dim3<T>
where
    World3<T>: Pod,
    Obstacle3<T>: Pod,
    AgentState3<T>: Pod,
    Job<T>: Pod,
{
    const DIMENSION: Dimension = Dimension::Three;
    type Real = T;
    type World = World3<T>;
    type Obstacle = Obstacle3<T>;
    type Agent = AgentState3<T>;
    type Job = Job<T>;
    fn world(s: &Scene, obstacle_start: u32) -> World3<T> {
        World3::new(s, obstacle_start)
    }
    fn job(j: &HostJob) -> Job<T> {
        Job::new(j)
    }
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Obstacle3<T> {
        Obstacle3::new(o, target)
    }
}

impl<T: Real> Records for Dim2<T>
where
    World2<T>: Pod,
    Obstacle2<T>: Pod,
    AgentState2<T>: Pod,
    Job<T>: Pod,
{
    const DIMENSION: Dimension = Dimension::Two;
    type Real = T;
    type World = World2<T>;
    type Obstacle = Obstacle2<T>;
    type Agent = AgentState2<T>;
    type Job = Job<T>;
    fn world(s: &Scene, obstacle_start: u32) -> World2<T> {
        World2::new(s, obstacle_start)
    }
    fn job(j: &HostJob) -> Job<T> {
        Job::new(j)
    }
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Obstacle2<T> {
        Obstacle2::new(o, target)
    }
}

/// The accessors both dimensions' agent states share, member for member.
macro_rules! agent_accessors {
    () => {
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
    };
}

impl<T: Real> AgentRecord for AgentState3<T> {
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self {
        let pos = v3(start);
        AgentState3 {
            pos,
            anchor: pos,
            world,
            job,
            outcome: OUTCOME_LIVE,
            obstacle: NO_OBSTACLE,
            ..Default::default()
        }
    }
    fn position(&self) -> [f64; 3] {
        self.pos.map(T::to_f64)
    }
    agent_accessors!();
}

impl<T: Real> AgentRecord for AgentState2<T> {
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self {
        let pos = v2(start);
        AgentState2 {
            pos,
            anchor: pos,
            world,
            job,
            outcome: OUTCOME_LIVE,
            obstacle: NO_OBSTACLE,
            ..Default::default()
        }
    }
    fn position(&self) -> [f64; 3] {
        [self.pos[0].to_f64(), self.pos[1].to_f64(), 0.0]
    }
    agent_accessors!();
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
