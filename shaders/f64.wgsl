// f64: the scalar of the advance modules built for `--precision f64` on adapters with
// SHADER_F64 and SHADER_INT64 (crates/engine/src/shaders.rs), with the constants of 1/P of the f64 CPU
// path (crates/math/src/consts.rs), so that the kernel does the oracle's operations in the oracle's
// order. Only what Vulkan offers in f64 is used: no log or exp (pictures stay in f32,
// raster.wgsl), and no frexp, whose f64 form naga writes with a 64-bit exponent that
// SPIR-V's FrexpStruct does not allow: exponents are read off the bits, as Rust does.
alias Real = f64;

// The mantissa's binary exponent moved into `exponent`: mantissa in [1, 2), read off the
// bits as crates/math/src/field.rs does (so a mantissa that is not positive and normal reads the same).
fn normalize(p: ScaledProduct) -> ScaledProduct {
    let bits = bitcast<u64>(p.mantissa);
    let biased = i32((bits >> 52u) & 0x7fflu);
    let mantissa = bitcast<f64>((bits & 0xffffffffffffflu) | (1023lu << 52u));
    return ScaledProduct(mantissa, p.exponent + (biased - 1023));
}

// The success radius as crates/math/src/flow.rs computes it: scale = 2^-e for tol's binary exponent e
// (-1023 for a subnormal tol), kept to f64's normal powers of two.
fn tolerance(tol: Real) -> Tolerance {
    let exponent = i32((bitcast<u64>(tol) >> 52u) & 0x7fflu) - 1023;
    let scale = bitcast<f64>(u64(clamp(-exponent, -1022, 1023) + 1023) << 52u);
    let scaled = tol * scale;
    return Tolerance(scale, scaled * scaled);
}
