//! World and job data laid out by lane: lane `l` of every vector belongs to the agent that
//! lane `l` runs, so a chunk may mix worlds (of one obstacle count) and jobs (of one field
//! kind and barrier choice) and still do only lane-wise arithmetic.

use super::lanes::{F64s, W};
use crate::Job;
use navfield_math::field::Scene;
use navfield_math::flow::tolerance;

#[derive(Clone, Debug)]
pub struct ObstacleLanes<const N: usize> {
    pub center: [F64s; N],
    pub a: [[F64s; N]; N],
    pub r2: F64s,
}

#[derive(Clone, Debug)]
pub struct LaneWorld<const N: usize> {
    pub obstacles: Vec<ObstacleLanes<N>>,
    pub center0: [F64s; N],
    pub radius0_sq: F64s,
    pub target: [F64s; N],
    pub q: [[F64s; N]; N],
    /// `1 / k`, as `field_h` computes it.
    pub inv_k: F64s,
    pub eta: F64s,
    pub eps: F64s,
    /// The job's `tolerance`, as `outcome_at` uses it.
    pub tol_scale: F64s,
    pub tol_scaled_sq: F64s,
}

impl<const N: usize> LaneWorld<N> {
    /// Lanes for worlds of `m` obstacles, all zero until loaded.
    pub fn new(m: usize) -> Self {
        let z = F64s::splat(0.0);
        LaneWorld {
            obstacles: vec![ObstacleLanes { center: [z; N], a: [[z; N]; N], r2: z }; m],
            center0: [z; N],
            radius0_sq: z,
            target: [z; N],
            q: [[z; N]; N],
            inv_k: z,
            eta: z,
            eps: z,
            tol_scale: z,
            tol_scaled_sq: z,
        }
    }

    /// Puts `scene` and `job` into lane `l`. The scene must have this world's obstacle count.
    pub fn load(&mut self, l: usize, scene: &Scene, job: &Job) {
        debug_assert!(l < W && scene.obstacles.len() == self.obstacles.len());
        for (lanes, ob) in self.obstacles.iter_mut().zip(&scene.obstacles) {
            for i in 0..N {
                lanes.center[i].0[l] = ob.center[i];
                for j in 0..N {
                    lanes.a[i][j].0[l] = ob.a[i][j];
                }
            }
            lanes.r2.0[l] = ob.r2;
        }
        for i in 0..N {
            self.center0[i].0[l] = scene.center0[i];
            self.target[i].0[l] = scene.target[i];
            for j in 0..N {
                self.q[i][j].0[l] = scene.q[i][j];
            }
        }
        self.radius0_sq.0[l] = scene.radius0_sq;
        self.inv_k.0[l] = 1.0 / job.field.k;
        self.eta.0[l] = job.flow.eta;
        self.eps.0[l] = job.flow.eps;
        let tol = tolerance(job.flow.tol);
        self.tol_scale.0[l] = tol.scale;
        self.tol_scaled_sq.0[l] = tol.scaled_sq;
    }
}
