//! `Backend::h_jacobian` on the GPU: `shaders/jacobian.wgsl`, one invocation per point, in
//! the backend's precision (f32, or f64 on adapters with SHADER_F64), with the 3-D records
//! for worlds of either dimension. Points go up relative to the target, in `Real`; `h` and
//! `grad h` come back padded to 3-D, as the CPU's do.

use super::layout::{Dim3, Real, Records};
use super::{GpuBackend, f32_k_problem, module, pipeline, uniform};
use crate::error::{Error, Result};
use crate::shaders::{Precision, jacobian_module};
use crate::simd::HJacobian;
use navfield_math::field::{Field, Scene};

/// `JacobianParams` of shaders/jacobian.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct JacobianParams {
    count: u32,
    row_width: u32,
    world: u32,
    _pad: u32,
}

/// Bytes of one `HJacobian` record of shaders/jacobian.wgsl: four rows (h, then grad h's)
/// of a `vec3<Real>` aligned as a `vec4`, `free` in the first row's fourth slot.
fn record_size(precision: Precision) -> usize {
    16 * precision_bytes(precision)
}

fn precision_bytes(precision: Precision) -> usize {
    match precision {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

impl GpuBackend {
    /// The `jacobian` pipeline, built when first asked for.
    fn jacobian_pipeline(&self) -> wgpu::ComputePipeline {
        let mut slot = self.jacobian.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert_with(|| {
            let m = module(&self.ctx, &jacobian_module(self.precision), "jacobian");
            pipeline(&self.ctx, &m, "jacobian", &[])
        })
        .clone()
    }

    /// `h` and `grad h` at `points` (padded to 3-D), `None` outside the free space.
    pub(super) fn run_h_jacobian(
        &self,
        scene: &Scene,
        field: &Field,
        points: &[[f64; 3]],
    ) -> Result<Vec<HJacobian>> {
        match self.precision {
            Precision::F32 => self.h_jacobian_in::<f32>(scene, field, points),
            Precision::F64 => self.h_jacobian_in::<f64>(scene, field, points),
        }
    }

    fn h_jacobian_in<T: Real>(
        &self,
        scene: &Scene,
        field: &Field,
        points: &[[f64; 3]],
    ) -> Result<Vec<HJacobian>>
    where
        Dim3<T>: Records<Real = T>,
    {
        let ctx = &self.ctx;
        if ctx.loop_limit.is_some_and(|limit| scene.obstacles.len() as u64 + 2 > u64::from(limit)) {
            return Err(self.beyond_loop_limit(scene.obstacles.len() as u32, 0));
        }
        if T::PRECISION == Precision::F32
            && let Some(problem) = f32_k_problem(scene, field)
        {
            return Err(Error::Input(problem));
        }
        let job = Dim3::<T>::job(&crate::Job { field: *field, flow: Default::default() });
        let scenes = self.scene_buffers::<Dim3<T>>(&[scene], &[job])?;
        let pipe = self.jacobian_pipeline();
        let elem = record_size(T::PRECISION);
        let word = precision_bytes(T::PRECISION);
        let tile = self.tile_len(elem);
        let target = scene.target;
        let mut out = Vec::with_capacity(points.len());
        for first in (0..points.len()).step_by(tile.max(1)) {
            let count = tile.min(points.len() - first);
            let (gx, gy, row_width) = ctx.dispatch_size(count);
            let p = JacobianParams { count: count as u32, row_width, world: 0, _pad: 0 };
            let params = uniform(ctx, bytemuck::bytes_of(&p));
            let pts: Vec<T> = points[first..first + count]
                .iter()
                .flat_map(|x| {
                    let r = super::layout::relative(x, &target);
                    [T::of(r[0]), T::of(r[1]), T::of(r[2]), T::of(0.0)]
                })
                .collect();
            let pbuf = ctx.storage_buffer("points", bytemuck::cast_slice(&pts));
            let values = ctx.storage_empty("h_jacobian", (count * elem) as u64);
            let group = scenes.bind(ctx, &pipe, &params, &[(4, &pbuf), (5, &values)]);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&pipe);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            let bytes = ctx.submit_and_read(enc, &values, (count * elem) as u64)?;
            let real =
                |at: usize| -> f64 { bytemuck::pod_read_unaligned::<T>(&bytes[at..at + word]).to_f64() };
            for i in 0..count {
                let base = i * elem;
                // `free` sits in the first row's slot after h (a u32 at h's end).
                let free_at = base + 3 * word;
                let free = u32::from_le_bytes(bytes[free_at..free_at + 4].try_into().expect("4 bytes"));
                if free == 0 {
                    out.push(None);
                    continue;
                }
                let row = |r: usize| -> [f64; 3] { std::array::from_fn(|c| real(base + (4 * r + c) * word)) };
                let mut h = row(0);
                let mut jh = [row(1), row(2), row(3)];
                // 2-D worlds run in the 3-D records: only the first two rows and columns count.
                if scene.dim == 2 {
                    h[2] = 0.0;
                    jh[2] = [0.0; 3];
                    jh[0][2] = 0.0;
                    jh[1][2] = 0.0;
                }
                out.push(Some((h, jh)));
            }
        }
        Ok(out)
    }
}
