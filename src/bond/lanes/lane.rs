//! One quantity of [`LANES`] bonds, and its IEEE arithmetic lane by lane.
//!
//! Every implementation does, in each lane, exactly the scalar operation (`+ − × ÷ √` and
//! negation, correctly rounded; never a fused multiply-add), so all of them give the same bits.
//! They differ only in the registers used: two SSE2 registers of two doubles (`Pair`, the
//! portable x86-64 build, in `x86.rs`), one AVX register of four (`Wide`, used where the
//! processor has AVX), or a plain array ([`Array`]) elsewhere. The compiler left the
//! plain-array form's square roots and divisions scalar, which is why x86-64 spells out the
//! intrinsics.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Bonds evaluated together.
pub const LANES: usize = 4;

/// The arithmetic the bond kernel needs of a lane type.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// Lane l from `a[l]`.
    fn from_array(a: [f64; LANES]) -> Self;
    /// Lane l into element l.
    fn to_array(self) -> [f64; LANES];
    /// Square root of every lane.
    fn sqrt(self) -> Self;
}

/// Lanes as a plain array (the reference form; the portable type off x86-64).
#[derive(Debug, Clone, Copy)]
pub struct Array([f64; LANES]);

macro_rules! array_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Array {
            type Output = Array;
            #[inline(always)]
            fn $method(self, o: Array) -> Array {
                Array(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
array_op!(Add, add, +);
array_op!(Sub, sub, -);
array_op!(Mul, mul, *);
array_op!(Div, div, /);

impl Neg for Array {
    type Output = Array;
    #[inline(always)]
    fn neg(self) -> Array {
        Array(self.0.map(|a| -a))
    }
}

impl Lane for Array {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Array([x; LANES])
    }
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        Array(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Array(self.0.map(f64::sqrt))
    }
}

thread_local! {
    /// Operations [`Counted`] lanes have done on this thread.
    static COUNTED_OPS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Lanes that count their arithmetic: every `+ − × ÷ √` adds one to a per-thread count (one
/// operation per lane, so the count is the flops of one bond); negation, a sign flip, adds
/// nothing. For the roofline (`tangle bench speed --roofline`), never for stepping.
#[derive(Debug, Clone, Copy)]
pub struct Counted(Array);

impl Counted {
    /// Operations counted on this thread so far.
    pub fn ops() -> u64 {
        COUNTED_OPS.with(|c| c.get())
    }

    fn count() {
        COUNTED_OPS.with(|c| c.set(c.get() + 1));
    }
}

macro_rules! counted_op {
    ($trait:ident, $method:ident) => {
        impl $trait for Counted {
            type Output = Counted;
            fn $method(self, o: Counted) -> Counted {
                Counted::count();
                Counted(self.0.$method(o.0))
            }
        }
    };
}
counted_op!(Add, add);
counted_op!(Sub, sub);
counted_op!(Mul, mul);
counted_op!(Div, div);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}

impl Lane for Counted {
    fn splat(x: f64) -> Self {
        Counted(Array::splat(x))
    }
    fn from_array(a: [f64; LANES]) -> Self {
        Counted(Array::from_array(a))
    }
    fn to_array(self) -> [f64; LANES] {
        self.0.to_array()
    }
    fn sqrt(self) -> Self {
        Counted::count();
        Counted(self.0.sqrt())
    }
}
