// One invocation per pixel (or per given point): the field's direction, log |g| and
// log phi_k, for pictures and for comparing with the f64 path. Always f32 (Real = f32):
// Vulkan has no f64 log or exp.

struct FieldSample {
    direction: Vec,
    log_norm: f32,
    log_phi: f32,
    free: u32,
    _pad0: u32,
    _pad1: u32,
}


// A grid of pixel centres on a plane through `origin` spanned by axes `axis_u`, `axis_v`;
// row 0 is the top (largest v). A dispatch covers `count` pixels from pixel `first` on.
struct RasterParams {
    origin: vec3<f32>,
    width: u32,
    u_min: f32,
    u_max: f32,
    v_min: f32,
    v_max: f32,
    height: u32,
    axis_u: u32,
    axis_v: u32,
    count: u32,
    row_width: u32,
    world: u32,
    first: u32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: RasterParams;
@group(0) @binding(4) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> samples: array<FieldSample>;

fn pixel_centre(i: u32) -> vec3<f32> {
    let col = i % params.width;
    let row = i / params.width;
    var x = params.origin;
    x[params.axis_u] = params.u_min + (f32(col) + 0.5) * (params.u_max - params.u_min) / f32(params.width);
    x[params.axis_v] = params.v_max - (f32(row) + 0.5) * (params.v_max - params.v_min) / f32(params.height);
    return x;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn raster(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * params.row_width;
    if i >= params.count {
        return;
    }
    samples[i] = field_sample(pixel_centre(params.first + i), worlds[params.world], jobs[0]);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn sample(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * params.row_width;
    if i >= params.count {
        return;
    }
    samples[i] = field_sample(points[i].xyz, worlds[params.world], jobs[0]);
}

fn log_phi(x: Vec, w: World, job: Job) -> f32 {
    let lf = log(f0(x, w));
    var lb = 0.0;
    let range = obstacle_range(w);
    for (var i = 0u; i < range.y; i++) {
        lb = lb + log(beta_i(x, obstacles[range.x + i]));
    }
    if has_outer_barrier(job) {
        lb = lb + log(beta0(x, w));
    }
    let z = lb - job.k * lf;
    var softplus: f32;
    if z > 0.0 {
        softplus = z + log(1.0 + exp(-z));
    } else {
        softplus = log(1.0 + exp(z));
    }
    return -softplus / job.k;
}

fn field_sample(x: Vec, w: World, job: Job) -> FieldSample {
    if !in_free_space(x, w) {
        return FieldSample(Vec(0.0), 0.0, 0.0, 0u, 0u, 0u);
    }
    let f = field_h(x, w, job);
    let n = norm(f.h);
    let log_norm = log(n) - (log(f.inv_p.mantissa) + f32(f.inv_p.exponent) * 0.6931471805599453);
    return FieldSample(f.h / n, log_norm, log_phi(x, w, job), 1u, 0u, 0u);
}
