//! Vectors and quaternions of [`LANES`] bonds (one lane value per component), with the few
//! operations the bond kernel needs, and the moves between them and nalgebra's types.

use super::lane::{LANES, Lane};
use nalgebra::{UnitQuaternion, Vector3};
use std::ops::{Add, Neg, Sub};

/// A vector of [`LANES`] bonds, one lane value per component.
#[derive(Debug, Clone, Copy)]
pub struct V<L> {
    /// x components.
    pub x: L,
    /// y components.
    pub y: L,
    /// z components.
    pub z: L,
}

impl<L: Lane> V<L> {
    /// Dot product per lane.
    #[inline(always)]
    pub fn dot(self, o: V<L>) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Cross product per lane.
    #[inline(always)]
    pub fn cross(self, o: V<L>) -> V<L> {
        V {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }

    /// Each lane's vector times that lane's scalar.
    #[inline(always)]
    pub fn scale(self, s: L) -> V<L> {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// Lane l from `f(l)`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> Vector3<f64>) -> V<L> {
        let (mut x, mut y, mut z) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            let a = f(l);
            (x[l], y[l], z[l]) = (a.x, a.y, a.z);
        }
        V {
            x: L::from_array(x),
            y: L::from_array(y),
            z: L::from_array(z),
        }
    }

    /// The lanes as vectors.
    #[inline(always)]
    pub fn lanes(self) -> [Vector3<f64>; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|l| Vector3::new(x[l], y[l], z[l]))
    }
}

impl<L: Lane> Add for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn add(self, o: V<L>) -> V<L> {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<L: Lane> Sub for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn sub(self, o: V<L>) -> V<L> {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl<L: Lane> Neg for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn neg(self) -> V<L> {
        V {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

/// A quaternion of [`LANES`] bonds: real part `w`, imaginary part `v`.
#[derive(Debug, Clone, Copy)]
pub struct Q<L> {
    /// Real parts.
    pub w: L,
    /// Imaginary parts.
    pub v: V<L>,
}

impl<L: Lane> Q<L> {
    /// Hamilton product self·o per lane.
    #[inline(always)]
    pub fn mul(self, o: Q<L>) -> Q<L> {
        Q {
            w: self.w * o.w - self.v.dot(o.v),
            v: o.v.scale(self.w) + self.v.scale(o.w) + self.v.cross(o.v),
        }
    }

    /// The conjugate (the inverse of a unit quaternion).
    #[inline(always)]
    pub fn conj(self) -> Q<L> {
        Q {
            w: self.w,
            v: -self.v,
        }
    }

    /// `x` turned by this unit quaternion: x + w·t + v × t with t = 2 v × x.
    #[inline(always)]
    pub fn rotate(self, x: V<L>) -> V<L> {
        let c = self.v.cross(x);
        let t = c + c;
        x + t.scale(self.w) + self.v.cross(t)
    }

    /// Lane l from `f(l)`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> UnitQuaternion<f64>) -> Q<L> {
        let (mut w, mut x, mut y, mut z) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            let q = f(l);
            (w[l], x[l], y[l], z[l]) = (q.w, q.i, q.j, q.k);
        }
        Q {
            w: L::from_array(w),
            v: V {
                x: L::from_array(x),
                y: L::from_array(y),
                z: L::from_array(z),
            },
        }
    }
}

/// Lane l from `f(l)`.
#[inline(always)]
pub fn gather<L: Lane>(f: impl Fn(usize) -> f64) -> L {
    L::from_array(std::array::from_fn(f))
}
