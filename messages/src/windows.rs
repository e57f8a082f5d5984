//! Read-out windows on the wire: the windows the estimator asks the camera
//! for (service [`Topic::Windows`](crate::Topic::Windows)), and the windows
//! a frame holds (in its header). Corners in fixed point,
//! [`WINDOW_UNITS_PER_PX`] units a pixel: integers, so a frame's header
//! and the pixels it holds agree exactly wherever they are read.

use iceoryx2::prelude::*;
use kinematics::nalgebra::Vector2;
use kinematics::windows::{Windows, MAX_WINDOWS};

use crate::{DecodeError, MAX_IMAGE_SIDE};

/// Fixed-point units of a window corner per pixel.
pub const WINDOW_UNITS_PER_PX: f64 = 256.0;

/// Windows as integers: `count` quadrilaterals `(x0, y0, …, x3, y3)`, or a
/// whole frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct WireWindows {
    /// 1: a whole frame (no quadrilateral counts); 0: the `count` windows.
    pub whole: u32,
    pub count: u32,
    pub quads: [[i32; 8]; MAX_WINDOWS],
}

impl Default for WireWindows {
    fn default() -> Self {
        Self::whole()
    }
}

impl WireWindows {
    /// A whole frame.
    pub fn whole() -> Self {
        Self { whole: 1, count: 0, quads: [[0; 8]; MAX_WINDOWS] }
    }

    /// `windows` on the wire (corners rounded to the nearest unit; one off
    /// the image by more than its largest side, or not finite, makes the
    /// whole frame).
    pub fn encode(windows: &Windows) -> Self {
        let mut out = Self::whole();
        if windows.full || windows.quads.len() > MAX_WINDOWS {
            return out;
        }
        let reach = 2.0 * f64::from(MAX_IMAGE_SIDE);
        for (slot, quad) in out.quads.iter_mut().zip(&windows.quads) {
            for (k, p) in quad.iter().enumerate() {
                if !(p.x.abs() <= reach && p.y.abs() <= reach) {
                    return Self::whole();
                }
                slot[2 * k] = (p.x * WINDOW_UNITS_PER_PX).round() as i32;
                slot[2 * k + 1] = (p.y * WINDOW_UNITS_PER_PX).round() as i32;
            }
        }
        out.whole = 0;
        out.count = windows.quads.len() as u32;
        out
    }

    /// Into `out` (its buffer reused), checked: the flag 0 or 1, the count
    /// at most [`MAX_WINDOWS`], every corner within twice the largest image
    /// side of the image.
    pub fn decode_into(&self, out: &mut Windows) -> Result<(), DecodeError> {
        out.clear();
        match self.whole {
            1 => {
                out.full = true;
                return Ok(());
            }
            0 => {}
            value => return Err(DecodeError::BadFlag { field: "windows.whole", value }),
        }
        let count = self.count as usize;
        if count > MAX_WINDOWS {
            return Err(DecodeError::TooManyWindows { count: self.count, max: MAX_WINDOWS });
        }
        let reach = 2 * MAX_IMAGE_SIDE as i64;
        for q in &self.quads[..count] {
            if q.iter().any(|&v| i64::from(v).abs() > reach * WINDOW_UNITS_PER_PX as i64) {
                return Err(DecodeError::WindowCorner { corners: *q });
            }
            let at = |k: usize| {
                Vector2::new(f64::from(q[2 * k]) / WINDOW_UNITS_PER_PX, f64::from(q[2 * k + 1]) / WINDOW_UNITS_PER_PX)
            };
            out.quads.push([at(0), at(1), at(2), at(3)]);
        }
        Ok(())
    }
}

/// The windows the estimator asks for, after the frame `after_sequence`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.WindowsSample.v1")]
pub struct WindowsSample {
    /// The sequence of the frame they follow.
    pub after_sequence: u64,
    /// The robot's id (its registry's `Robot::ID`), checked on decoding.
    pub robot: u32,
    pub reserved: u32,
    pub windows: WireWindows,
}

impl WindowsSample {
    pub fn new(robot: u32, after_sequence: u64, windows: &Windows) -> Self {
        Self { after_sequence, robot, reserved: 0, windows: WireWindows::encode(windows) }
    }

    /// Into `out`, checked (the robot's id too).
    pub fn decode_into(&self, robot: u32, out: &mut Windows) -> Result<(), DecodeError> {
        if self.robot != robot {
            return Err(DecodeError::WrongRobot { topic: "windows", expected: robot, found: self.robot });
        }
        self.windows.decode_into(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::windows::band;

    #[test]
    fn windows_cross_the_wire_and_bad_ones_are_refused() {
        let mut w = Windows::default();
        w.push(band(&Vector2::new(10.25, 3.5), &Vector2::new(200.0, 90.0), &Vector2::new(-0.4, 0.9165), 4.5, 1.0));
        w.push(band(&Vector2::new(0.0, 0.0), &Vector2::new(5.0, 0.0), &Vector2::new(0.0, 1.0), 1.0, 0.0));
        let wire = WindowsSample::new(3, 17, &w);
        let mut back = Windows::default();
        wire.decode_into(3, &mut back).unwrap();
        assert!(!back.full && back.quads.len() == 2);
        for (a, b) in w.quads.iter().zip(&back.quads) {
            for (p, q) in a.iter().zip(b) {
                assert!((p - q).norm() < 0.5 / WINDOW_UNITS_PER_PX * 1.5, "{p} {q}");
            }
        }
        assert!(wire.decode_into(4, &mut back).is_err(), "another robot's");
        let mut bad = wire;
        bad.windows.count = MAX_WINDOWS as u32 + 1;
        assert!(bad.decode_into(3, &mut back).is_err());
        let mut bad = wire;
        bad.windows.whole = 2;
        assert!(bad.decode_into(3, &mut back).is_err());
        let mut bad = wire;
        bad.windows.quads[1][3] = i32::MAX;
        assert!(bad.decode_into(3, &mut back).is_err());
        // a whole frame, and what cannot be carried, is a whole frame
        WindowsSample::new(3, 0, &Windows::full()).decode_into(3, &mut back).unwrap();
        assert!(back.full);
        let mut far = Windows::default();
        far.push([Vector2::new(f64::NAN, 0.0); 4]);
        assert_eq!(WireWindows::encode(&far), WireWindows::whole());
    }
}
