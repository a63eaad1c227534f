// f32: the scalar of every module by default (crates/engine/src/shaders.rs), with the constants of 1/P
// sized to f32's range (crates/engine/src/shaders.rs, the *_F32 twins).
alias Real = f32;

// The mantissa's binary exponent moved into `exponent`: mantissa in [1, 2).
fn normalize(p: ScaledProduct) -> ScaledProduct {
    let parts = frexp(p.mantissa);
    return ScaledProduct(2.0 * parts.fract, p.exponent + parts.exp - 1);
}

// The success radius as outcome_at compares it: |x - x*| < tol as
// |scale (x - x*)|^2 < (scale tol)^2, with scale the power of two that brings scale tol into
// [1, 2), kept to f32's normal powers of two. Exact scaling: the plain squared test wherever
// that one neither underflows nor overflows, and right where it would (below about 1e-19).
fn tolerance(tol: Real) -> Tolerance {
    let exponent = i32((bitcast<u32>(tol) >> 23u) & 0xffu) - 127;
    let scale = bitcast<f32>(u32(clamp(-exponent, -126, 127) + 127) << 23u);
    let scaled = tol * scale;
    return Tolerance(scale, scaled * scaled);
}
