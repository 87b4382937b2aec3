//! The x86-64 lane types: [`Pair`] (SSE2, part of every x86-64 processor) and [`Wide`] (AVX).
//!
//! SAFETY of every `unsafe` block here: SSE2 is always present; `Wide`'s AVX intrinsics run
//! only inside the bond kernel compiled for AVX, entered after checking that the processor
//! has it; loads and stores stay inside their four-element arrays.

use super::lane::{LANES, Lane};
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four lanes in two SSE2 registers.
#[derive(Debug, Clone, Copy)]
pub struct Pair(__m128d, __m128d);

/// Four lanes in one AVX register. Its operations are safe functions that execute AVX
/// instructions, so it must only be used inside the kernel entered after the AVX check
/// (`evaluate_all_avx` in the kernel's module): nothing else in the crate names it.
#[derive(Debug, Clone, Copy)]
pub struct Wide(__m256d);

macro_rules! pair_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Pair {
            type Output = Pair;
            #[inline(always)]
            fn $method(self, o: Pair) -> Pair {
                unsafe { Pair($intrinsic(self.0, o.0), $intrinsic(self.1, o.1)) }
            }
        }
    };
}
pair_op!(Add, add, _mm_add_pd);
pair_op!(Sub, sub, _mm_sub_pd);
pair_op!(Mul, mul, _mm_mul_pd);
pair_op!(Div, div, _mm_div_pd);

impl Neg for Pair {
    type Output = Pair;
    #[inline(always)]
    fn neg(self) -> Pair {
        // Flipping the sign bit is exactly the scalar negation.
        unsafe {
            let sign = _mm_set1_pd(-0.0);
            Pair(_mm_xor_pd(self.0, sign), _mm_xor_pd(self.1, sign))
        }
    }
}

impl Lane for Pair {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        unsafe { Pair(_mm_set1_pd(x), _mm_set1_pd(x)) }
    }
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        unsafe { Pair(_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(a.as_ptr().add(2))) }
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        let mut a = [0.0; LANES];
        unsafe {
            _mm_storeu_pd(a.as_mut_ptr(), self.0);
            _mm_storeu_pd(a.as_mut_ptr().add(2), self.1);
        }
        a
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        unsafe { Pair(_mm_sqrt_pd(self.0), _mm_sqrt_pd(self.1)) }
    }
}

macro_rules! wide_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Wide {
            type Output = Wide;
            #[inline(always)]
            fn $method(self, o: Wide) -> Wide {
                unsafe { Wide($intrinsic(self.0, o.0)) }
            }
        }
    };
}
wide_op!(Add, add, _mm256_add_pd);
wide_op!(Sub, sub, _mm256_sub_pd);
wide_op!(Mul, mul, _mm256_mul_pd);
wide_op!(Div, div, _mm256_div_pd);

impl Neg for Wide {
    type Output = Wide;
    #[inline(always)]
    fn neg(self) -> Wide {
        unsafe { Wide(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
    }
}

impl Lane for Wide {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        unsafe { Wide(_mm256_set1_pd(x)) }
    }
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        unsafe { Wide(_mm256_loadu_pd(a.as_ptr())) }
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        let mut a = [0.0; LANES];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        unsafe { Wide(_mm256_sqrt_pd(self.0)) }
    }
}
