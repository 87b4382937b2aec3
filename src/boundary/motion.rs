//! Prescribed rigid translation of a boundary, evaluated at time t.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// How a boundary moves; offsets are added to its reference shape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Motion {
    /// Does not move.
    Fixed,
    /// Constant velocity (m/s) from `start_time` (s) on, with `start_offset` (m) at that time.
    Linear {
        /// Velocity, m/s.
        velocity: Vector3<f64>,
        /// Time the motion starts, s.
        start_time: f64,
        /// Offset already accumulated at `start_time`, m.
        start_offset: Vector3<f64>,
    },
    /// offset = A·sin(2πf(t − t₀))·axis for t ≥ t₀ (vibration of the container).
    Sinusoid {
        /// Unit direction.
        axis: Vector3<f64>,
        /// Amplitude A, m.
        amplitude: f64,
        /// Frequency f, Hz.
        frequency: f64,
        /// Phase origin t₀, s.
        start_time: f64,
    },
}

impl Motion {
    /// Displacement from the reference position at time `t`, m.
    #[inline]
    pub fn offset(&self, t: f64) -> Vector3<f64> {
        match *self {
            Motion::Fixed => Vector3::zeros(),
            Motion::Linear {
                velocity,
                start_time,
                start_offset,
            } => start_offset + velocity * (t - start_time).max(0.0),
            Motion::Sinusoid {
                axis,
                amplitude,
                frequency,
                start_time,
            } => {
                let phase = 2.0 * std::f64::consts::PI * frequency * (t - start_time).max(0.0);
                axis * (amplitude * phase.sin())
            }
        }
    }

    /// Velocity at time `t`, m/s.
    #[inline]
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        match *self {
            Motion::Fixed => Vector3::zeros(),
            Motion::Linear {
                velocity,
                start_time,
                ..
            } => {
                if t >= start_time {
                    velocity
                } else {
                    Vector3::zeros()
                }
            }
            Motion::Sinusoid {
                axis,
                amplitude,
                frequency,
                start_time,
            } => {
                if t < start_time {
                    return Vector3::zeros();
                }
                let omega = 2.0 * std::f64::consts::PI * frequency;
                axis * (amplitude * omega * (omega * (t - start_time)).cos())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_velocity_is_offset_derivative() {
        let m = Motion::Sinusoid {
            axis: Vector3::z(),
            amplitude: 2.5e-3,
            frequency: 30.0,
            start_time: 0.1,
        };
        let t = 0.1234;
        let h = 1e-7;
        let fd = (m.offset(t + h) - m.offset(t - h)) / (2.0 * h);
        assert!((fd - m.velocity(t)).norm() < 1e-6);
        assert_eq!(m.offset(0.05), Vector3::zeros());
    }

    #[test]
    fn linear_motion_accumulates() {
        let m = Motion::Linear {
            velocity: Vector3::new(1e-3, 0.0, 0.0),
            start_time: 1.0,
            start_offset: Vector3::new(0.5e-3, 0.0, 0.0),
        };
        assert_eq!(m.offset(0.0).x, 0.5e-3);
        assert!((m.offset(3.0).x - 2.5e-3).abs() < 1e-15);
    }
}
