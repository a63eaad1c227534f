//! The `#[repr(C)]` twins of the WGSL structs, member for member with explicit padding.
//! A test checks every offset and size against naga's layout of the shaders, for both
//! precisions. The records of `shaders/dim3.wgsl` end in 3, those of `shaders/dim2.wgsl` in
//! 2; they hold `Real`s, f32 or f64 (`shaders/f32.wgsl`, `shaders/f64.wgsl`). Positions are
//! relative to the world's target, taken in f64 before rounding (`relative`).

use std::marker::PhantomData;

use bytemuck::{Pod, Zeroable};

use crate::Job as HostJob;
use crate::shaders::{Dimension, Precision};
use crate::shaders::{NO_OBSTACLE, OUTCOME_LIVE};
use navfield_math::field::{FieldKind, ObstacleData, Scene};

/// The scalar of the flow kernels' records: what `Real` is in the WGSL.
pub trait Real: Pod + Default + PartialEq + std::fmt::Debug + Send + Sync {
    /// The `Precision` whose modules use this scalar.
    const PRECISION: Precision;
    /// `v` rounded to this scalar (to nearest; beyond f32's range, to infinity).
    fn of(v: f64) -> Self;
    /// The value widened back to f64, exactly.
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
    /// Row 0.
    pub r0: [T; 3],
    /// Padding: a `vec3` is aligned as a `vec4`.
    pub _pad0: T,
    /// Row 1.
    pub r1: [T; 3],
    /// Padding.
    pub _pad1: T,
    /// Row 2.
    pub r2: [T; 3],
    /// Padding.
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
    /// Entry (0, 0).
    pub xx: T,
    /// Entry (0, 1), which is also (1, 0).
    pub xy: T,
    /// Entry (1, 1).
    pub yy: T,
    /// Padding: a struct member of a uniform buffer takes a multiple of 16 bytes.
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
    /// The centre `c_i`, relative to the world's target.
    pub center: [T; 3],
    /// `r_i^2 / 2`.
    pub r2: T,
    /// `A_i / 2`.
    pub a: Sym3<T>,
}

impl<T: Real> Obstacle3<T> {
    /// The record of `o`, in a world whose target is `target`.
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle3 { center: v3(&relative(&o.center, target)), r2: T::of(0.5 * o.r2), a: Sym3::new(&o.a, 0.5) }
    }
}

/// The 2-D obstacle record, as `Obstacle3`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Obstacle2<T> {
    /// The centre `c_i`, relative to the world's target.
    pub center: [T; 2],
    /// `r_i^2 / 2`.
    pub r2: T,
    /// Padding, so that `a` starts at a multiple of 16 bytes.
    pub _pad0: T,
    /// `A_i / 2`.
    pub a: Sym2<T>,
}

impl<T: Real> Obstacle2<T> {
    /// The record of `o`, in a world whose target is `target`.
    pub fn new(o: &ObstacleData, target: &[f64; 3]) -> Self {
        Obstacle2 {
            center: v2(&relative(&o.center, target)),
            r2: T::of(0.5 * o.r2),
            _pad0: T::default(),
            a: Sym2::new(&o.a, 0.5),
        }
    }
}

/// One 3-D world: workspace, potential and its obstacles as a range of the obstacle buffer.
/// The target is the origin of the shaders' coordinates, so it has no member.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct World3<T> {
    /// The workspace centre `c0`, relative to the target.
    pub center0: [T; 3],
    /// `R0^2`.
    pub radius0_sq: T,
    /// The potential's `Q`.
    pub q: Sym3<T>,
    /// Index of the world's first obstacle in the batch's obstacle buffer.
    pub obstacle_start: u32,
    /// How many obstacles follow it.
    pub obstacle_count: u32,
    /// Padding: fills the f64 record to a multiple of its 32-byte alignment (one layout for
    /// both precisions).
    pub _pad: [u32; 6],
}

impl<T: Real> World3<T> {
    /// The record of `s`, whose obstacles start at `obstacle_start` in the obstacle buffer.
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

/// One 2-D world, as `World3`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct World2<T> {
    /// The workspace centre `c0`, relative to the target.
    pub center0: [T; 2],
    /// The potential's `Q`.
    pub q: Sym2<T>,
    /// `R0^2`.
    pub radius0_sq: T,
    /// Padding.
    pub _pad0: T,
    /// Index of the world's first obstacle in the batch's obstacle buffer.
    pub obstacle_start: u32,
    /// How many obstacles follow it.
    pub obstacle_count: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

impl<T: Real> World2<T> {
    /// The record of `s`, whose obstacles start at `obstacle_start` in the obstacle buffer.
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

/// A job (`crate::Job`) as the shaders read it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Job<T> {
    /// The field's `k`.
    pub k: T,
    /// The step length `eta`, in world length units.
    pub eta: T,
    /// The normalization constant `eps`.
    pub eps: T,
    /// The success radius, as `Real::tol` gives it.
    pub tol: T,
    /// The step budget.
    pub max_steps: u32,
    /// The field kind, `FIELD_NAVIGATION` or `FIELD_CORRECTED`.
    pub kind: u32,
    /// 1 with the workspace barrier, 0 without.
    pub outer_barrier: u32,
    /// 1 with stall detection, 0 without.
    pub stall: u32,
}

impl<T: Real> Job<T> {
    /// The record of the host's job `j`.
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
        FieldKind::Navigation => crate::shaders::FIELD_NAVIGATION,
        FieldKind::Corrected => crate::shaders::FIELD_CORRECTED,
    }
}

/// A job's known equilibria to stop at: `count` points of the points buffer from `start`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StopRange {
    /// Index of the job's first point in the points buffer (in points, not scalars).
    pub start: u32,
    /// How many points the job has; 0 for none.
    pub count: u32,
}

/// One field sample as `shaders/raster.wgsl` writes it, always f32 (`field::FieldSample` in
/// f64 is what the backend returns).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FieldSample {
    /// `g / |g|`; in 2-D the third component is 0.
    pub direction: [f32; 3],
    /// `log |g|`.
    pub log_norm: f32,
    /// `log phi_k`.
    pub log_phi: f32,
    /// 1 in free space, 0 outside it (the other members are then not read).
    pub free: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}

/// The parameters of one `advance` dispatch (binding 0, uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AdvanceParams {
    /// The tile's moving agents: invocations at or past it do nothing.
    pub count: u32,
    /// The most steps each agent takes in this dispatch.
    pub steps: u32,
    /// Invocations per row of the dispatch grid (`GpuContext::dispatch_size`): an
    /// invocation's agent is `gid.x + gid.y * row_width`.
    pub row_width: u32,
    /// Padding.
    pub _pad0: u32,
}

/// One 3-D agent's state, which `advance` carries from dispatch to dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentState3<T> {
    /// The position `x_t`, relative to the world's target.
    pub pos: [T; 3],
    /// Padding.
    pub _pad0: T,
    /// The stall detector's anchor (`flow::StallState`), relative to the target.
    pub anchor: [T; 3],
    /// Padding.
    pub _pad1: T,
    /// Steps taken so far, `t`.
    pub steps: u32,
    /// The stall detector's count of quiet windows.
    pub quiet_windows: u32,
    /// Index of the agent's world in the batch.
    pub world: u32,
    /// Index of its job in the batch.
    pub job: u32,
    /// Its outcome code, or `OUTCOME_LIVE` while it moves.
    pub outcome: u32,
    /// The obstacle it entered, or `NO_OBSTACLE`.
    pub obstacle: u32,
    /// Padding.
    pub _pad2: u32,
    /// Padding.
    pub _pad3: u32,
}

/// One 2-D agent's state, as `AgentState3`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentState2<T> {
    /// The position `x_t`, relative to the world's target.
    pub pos: [T; 2],
    /// The stall detector's anchor, relative to the target.
    pub anchor: [T; 2],
    /// Steps taken so far, `t`.
    pub steps: u32,
    /// The stall detector's count of quiet windows.
    pub quiet_windows: u32,
    /// Index of the agent's world in the batch.
    pub world: u32,
    /// Index of its job in the batch.
    pub job: u32,
    /// Its outcome code, or `OUTCOME_LIVE` while it moves.
    pub outcome: u32,
    /// The obstacle it entered, or `NO_OBSTACLE`.
    pub obstacle: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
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
    /// The scalar, f32 or f64.
    type Real: Real;
    /// The world record (`World3` or `World2`).
    type World: Pod;
    /// The obstacle record (`Obstacle3` or `Obstacle2`).
    type Obstacle: Pod;
    /// The agent state (`AgentState3` or `AgentState2`).
    type Agent: Pod + AgentRecord;
    /// The job record (`Job`, the same in both dimensions).
    type Job: Pod;
    /// The record of world `s`, its obstacles from `obstacle_start` in the obstacle buffer.
    fn world(s: &Scene, obstacle_start: u32) -> Self::World;
    /// The record of the host's job `j`.
    fn job(j: &HostJob) -> Self::Job;
    /// The record of obstacle `o`, relative to its world's `target`.
    fn obstacle(o: &ObstacleData, target: &[f64; 3]) -> Self::Obstacle;
}

/// An agent's state as the advance shader keeps it.
pub trait AgentRecord: Copy + Send + Sync {
    /// A live agent at `start` (relative to the target, padded to 3-D) in world `world`
    /// running job `job`.
    fn start(start: &[f64; 3], world: u32, job: u32) -> Self;
    /// The position relative to the target, padded to 3-D.
    fn position(&self) -> [f64; 3];
    /// Steps taken so far.
    fn steps(&self) -> u32;
    /// Index of the agent's world in the batch.
    fn world(&self) -> u32;
    /// The outcome code, `OUTCOME_LIVE` while the agent moves.
    fn outcome(&self) -> u32;
    /// The obstacle entered, `NO_OBSTACLE` for none.
    fn obstacle(&self) -> u32;
}

/// The 3-D records in precision `T`.
pub struct Dim3<T>(PhantomData<T>);
/// The 2-D records in precision `T`.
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

/// The parameters of one `raster` or `sample` dispatch (binding 0, uniform): a `Grid` in
/// f32, relative to the world's target. `sample` reads only `count`, `row_width`, `world`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RasterParams {
    /// The grid's `origin`, relative to the target.
    pub origin: [f32; 3],
    /// Pixels per row.
    pub width: u32,
    /// The box's lower end along `axis_u`, relative to the target.
    pub u_min: f32,
    /// Its upper end along `axis_u`.
    pub u_max: f32,
    /// The box's lower end along `axis_v`.
    pub v_min: f32,
    /// Its upper end along `axis_v` (row 0's side).
    pub v_max: f32,
    /// Rows.
    pub height: u32,
    /// The coordinate along columns.
    pub axis_u: u32,
    /// The coordinate along rows.
    pub axis_v: u32,
    /// Samples in this dispatch.
    pub count: u32,
    /// Invocations per row of the dispatch grid, as in `AdvanceParams`.
    pub row_width: u32,
    /// Index of the world sampled in the worlds buffer.
    pub world: u32,
    /// Pixel index of this dispatch's first sample: a large grid is rastered in tiles.
    pub first: u32,
    /// Padding.
    pub _pad0: u32,
}
