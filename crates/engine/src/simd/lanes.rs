//! `W` f64 lanes and their masks, as plain arrays with lane-wise loops.
//!
//! The loops are written so that LLVM turns each operation into vector instructions (two zmm
//! under AVX-512, four ymm under AVX2) once the kernel is compiled for that instruction set;
//! every lane does exactly the IEEE operation the scalar code does, so results do not depend
//! on the instruction set. Nothing here fuses a multiply and an add.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Lanes per vector: two AVX-512 registers of f64. A step is one long chain of dependent
/// operations (divisions and a square root among them); two independent chains per
/// instruction keep the units busy while one waits (measured: 8 lanes ran about 25% slower).
pub const W: usize = 16;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct F64s(pub [f64; W]);

/// Lane `l` is set when `0[l]` is all ones (and clear when 0): masks as wide as the f64
/// lanes, so comparisons, selects and reductions stay in vector registers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Mask(pub [u64; W]);

impl F64s {
    #[inline(always)]
    pub fn splat(v: f64) -> F64s {
        F64s([v; W])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F64s {
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = f(self.0[l]);
        }
        F64s(out)
    }

    #[inline(always)]
    fn zip(self, o: F64s, f: impl Fn(f64, f64) -> f64) -> F64s {
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = f(self.0[l], o.0[l]);
        }
        F64s(out)
    }

    #[inline(always)]
    fn test(self, o: F64s, f: impl Fn(f64, f64) -> bool) -> Mask {
        let mut out = [0; W];
        for l in 0..W {
            out[l] = if f(self.0[l], o.0[l]) { !0 } else { 0 };
        }
        Mask(out)
    }

    #[inline(always)]
    pub fn sqrt(self) -> F64s {
        self.map(f64::sqrt)
    }

    #[inline(always)]
    pub fn lt(self, o: F64s) -> Mask {
        self.test(o, |a, b| a < b)
    }

    #[inline(always)]
    pub fn le(self, o: F64s) -> Mask {
        self.test(o, |a, b| a <= b)
    }

    #[inline(always)]
    pub fn ge(self, o: F64s) -> Mask {
        self.test(o, |a, b| a >= b)
    }

    #[inline(always)]
    pub fn eq(self, o: F64s) -> Mask {
        self.test(o, |a, b| a == b)
    }
}

impl Mask {
    #[inline(always)]
    pub fn none() -> Mask {
        Mask([0; W])
    }

    #[inline(always)]
    pub fn get(self, l: usize) -> bool {
        self.0[l] != 0
    }

    #[inline(always)]
    pub fn set(&mut self, l: usize, on: bool) {
        self.0[l] = if on { !0 } else { 0 };
    }

    #[inline(always)]
    pub fn any(self) -> bool {
        let mut r = 0;
        for l in 0..W {
            r |= self.0[l];
        }
        r != 0
    }

    #[inline(always)]
    pub fn all(self) -> bool {
        let mut r = !0;
        for l in 0..W {
            r &= self.0[l];
        }
        r != 0
    }

    /// `if self { a } else { b }`, lane by lane, on the bits.
    #[inline(always)]
    pub fn select(self, a: F64s, b: F64s) -> F64s {
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = f64::from_bits((a.0[l].to_bits() & self.0[l]) | (b.0[l].to_bits() & !self.0[l]));
        }
        F64s(out)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64s {
            type Output = F64s;
            #[inline(always)]
            fn $method(self, o: F64s) -> F64s {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F64s {
    type Output = F64s;
    #[inline(always)]
    fn neg(self) -> F64s {
        self.map(|a| -a)
    }
}

macro_rules! mask_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Mask {
            type Output = Mask;
            #[inline(always)]
            fn $method(self, o: Mask) -> Mask {
                let mut out = [0; W];
                for l in 0..W {
                    out[l] = self.0[l] $op o.0[l];
                }
                Mask(out)
            }
        }
    };
}
mask_op!(BitOr, bitor, |);
mask_op!(BitAnd, bitand, &);

impl Not for Mask {
    type Output = Mask;
    #[inline(always)]
    fn not(self) -> Mask {
        let mut out = [0; W];
        for l in 0..W {
            out[l] = !self.0[l];
        }
        Mask(out)
    }
}
