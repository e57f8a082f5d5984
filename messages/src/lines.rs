//! Wire type of the leg-lines service: per leg the Plücker line in the camera
//! frame with its fit quality, the end-effector point they imply, and the
//! stamps that let the latency be split per stage.
//!
//! Decoding checks what a Plücker line must satisfy (`|u| = 1`, `u · h = 0`
//! within [`PLUCKER_TOLERANCE`]) for every leg, valid or not (an invalid
//! leg carries the estimator's prediction, still a line), and a finite, non-
//! negative residual for valid legs. An invalid leg's residual is not a
//! measurement: it decodes as NaN whatever was sent.

use iceoryx2::prelude::*;
use kinematics::nalgebra::Vector3;

use kinematics::stage::LegEstimate;
use kinematics::Line;

use crate::{check_count, check_slots, decode_flag, DecodeError, MAX_LEGS};

/// Tolerance of the Plücker checks on decoding: `||u| − 1|` and `|u · h| / max(1, |h|)`.
pub const PLUCKER_TOLERANCE: f64 = 1e-6;

/// One leg's line and fit quality.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.LegLineWire.v1")]
pub struct LegLineWire {
    /// Unit direction `u` and moment `h = P × u` (camera frame, m).
    pub u: [f64; 3],
    pub h: [f64; 3],
    /// RMS distance of the edge points to the fitted edges (px).
    pub residual_px: f64,
    /// Edge points used in the fit.
    pub points: u32,
    /// 1: the leg was measured this frame; 0: not seen, line is the prediction.
    pub valid: u32,
}

impl LegLineWire {
    const ZERO: Self = Self { u: [0.0; 3], h: [0.0; 3], residual_px: 0.0, points: 0, valid: 0 };
}

/// The estimator's output per frame (service [`Topic::Lines`](crate::Topic::Lines)).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.LinesSample.v3")]
pub struct LinesSample {
    /// Stamp of the plant state the frame was rendered from.
    pub state_stamp_ns: u64,
    pub sequence: u64,
    /// When the estimator started and finished this estimate (ns of the run's clock).
    pub estimate_start_ns: u64,
    pub estimate_end_ns: u64,
    /// Used entries of `legs`.
    pub leg_count: u32,
    /// 1 when `end_effector_b` holds the lines' intersection (all legs valid).
    pub has_end_effector: u32,
    /// End-effector point in the base frame (m); zeros when absent.
    pub end_effector_b: [f64; 3],
    /// 1 when `pose` holds the estimated platform pose (a robot with an
    /// orientation); 0: all zeros.
    pub has_pose: u32,
    /// The robot's id, checked on decoding.
    pub robot: u32,
    /// The pose the lines give, `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub pose: [f64; 6],
    pub legs: [LegLineWire; MAX_LEGS],
}

impl LinesSample {
    /// The lines of any robot's observed legs, the end-effector point and
    /// the pose (six numbers) they give, when they give them.
    pub fn from_legs(
        state_stamp_ns: u64,
        sequence: u64,
        (estimate_start_ns, estimate_end_ns): (u64, u64),
        observed: &[LegEstimate],
        end_effector_b: Option<[f64; 3]>,
        pose: Option<[f64; 6]>,
    ) -> Self {
        let mut legs = [LegLineWire::ZERO; MAX_LEGS];
        for (wire, leg) in legs.iter_mut().zip(observed) {
            *wire = LegLineWire {
                u: leg.line_c.u.into(),
                h: leg.line_c.h.into(),
                residual_px: if leg.valid { leg.residual_px } else { 0.0 },
                points: leg.points,
                valid: u32::from(leg.valid),
            };
        }
        Self {
            state_stamp_ns,
            sequence,
            estimate_start_ns,
            estimate_end_ns,
            leg_count: observed.len().min(MAX_LEGS) as u32,
            has_end_effector: u32::from(end_effector_b.is_some()),
            end_effector_b: end_effector_b.unwrap_or([0.0; 3]),
            has_pose: u32::from(pose.is_some()),
            robot: 0,
            pose: pose.unwrap_or([0.0; 6]),
            legs,
        }
    }

    /// The checks every lines sample gets: count, time order, unused legs,
    /// each leg's line; returns the legs.
    pub fn decode_legs<const N: usize>(&self) -> Result<[LegEstimate; N], DecodeError> {
        let s = self;
        let n = check_count("lines.leg_count", s.leg_count, N)?;
        if s.estimate_end_ns < s.estimate_start_ns {
            return Err(DecodeError::TimeOrder {
                start_field: "lines.estimate_start_ns",
                start_ns: s.estimate_start_ns,
                end_field: "lines.estimate_end_ns",
                end_ns: s.estimate_end_ns,
            });
        }
        for (index, unused) in s.legs.iter().enumerate().skip(n) {
            if *unused != LegLineWire::ZERO {
                return Err(DecodeError::UnusedLegNotZero { index });
            }
        }
        let mut legs = [LegEstimate {
            line_c: Line { u: Vector3::x(), h: Vector3::zeros() },
            valid: false,
            residual_px: f64::NAN,
            points: 0,
        }; N];
        for (leg, (out, wire)) in legs.iter_mut().zip(&s.legs).enumerate() {
            *out = decode_leg(leg, wire)?;
        }
        Ok(legs)
    }

    /// The end-effector point, when the sample carries one.
    pub fn decode_end_effector(&self) -> Result<Option<Vector3<f64>>, DecodeError> {
        if decode_flag("lines.has_end_effector", self.has_end_effector)? {
            check_slots("lines.end_effector_b", &self.end_effector_b, 3)?;
            Ok(Some(Vector3::from(self.end_effector_b)))
        } else {
            check_slots("lines.end_effector_b", &self.end_effector_b, 0)?;
            Ok(None)
        }
    }

    /// The pose (six numbers), when the sample carries one.
    pub fn decode_pose(&self) -> Result<Option<[f64; 6]>, DecodeError> {
        if decode_flag("lines.has_pose", self.has_pose)? {
            check_slots("lines.pose", &self.pose, 6)?;
            Ok(Some(self.pose))
        } else {
            check_slots("lines.pose", &self.pose, 0)?;
            Ok(None)
        }
    }
}

fn decode_leg(leg: usize, wire: &LegLineWire) -> Result<LegEstimate, DecodeError> {
    for (field, values) in [("u", &wire.u), ("h", &wire.h)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(DecodeError::NonFiniteLeg { leg, field, index, value });
        }
    }
    let (u, h) = (Vector3::from(wire.u), Vector3::from(wire.h));
    let norm = u.norm();
    if !((norm - 1.0).abs() <= PLUCKER_TOLERANCE) {
        return Err(DecodeError::NotUnitDirection { leg, norm });
    }
    let dot = u.dot(&h);
    if !(dot.abs() <= PLUCKER_TOLERANCE * h.norm().max(1.0)) {
        return Err(DecodeError::NotPlucker { leg, dot });
    }
    let valid = decode_flag("lines.legs.valid", wire.valid)?;
    if valid && !(wire.residual_px >= 0.0 && wire.residual_px.is_finite()) {
        return Err(DecodeError::BadResidual { leg, residual_px: wire.residual_px });
    }
    Ok(LegEstimate {
        line_c: Line { u, h },
        valid,
        residual_px: if valid { wire.residual_px } else { f64::NAN },
        points: wire.points,
    })
}

// The layouts have no implicit padding: each size is the sum of its fields.
const _: () = assert!(core::mem::size_of::<LegLineWire>() == 6 * 8 + 8 + 4 + 4);
const _: () = assert!(core::mem::size_of::<LinesSample>() == 4 * 8 + 2 * 4 + 3 * 8 + 2 * 4 + 6 * 8 + MAX_LEGS * 64);

#[cfg(test)]
mod tests {
    use super::*;

    /// Two legs and the end effector, as a two-leg robot sends them.
    #[derive(Debug, PartialEq)]
    struct LegLines {
        state_stamp_ns: u64,
        legs: [LegEstimate; 2],
        end_effector_b: Option<Vector3<f64>>,
    }

    impl LinesSample {
        fn from_lines(l: &LegLines, sequence: u64, start_ns: u64, end_ns: u64) -> Self {
            let e = l.end_effector_b.map(Into::into);
            Self::from_legs(l.state_stamp_ns, sequence, (start_ns, end_ns), &l.legs, e, None)
        }
    }

    impl TryFrom<&LinesSample> for LegLines {
        type Error = DecodeError;

        fn try_from(s: &LinesSample) -> Result<Self, DecodeError> {
            let legs = s.decode_legs::<2>()?;
            Ok(Self { state_stamp_ns: s.state_stamp_ns, legs, end_effector_b: s.decode_end_effector()? })
        }
    }

    fn lines() -> LegLines {
        let l0 = Line::from_point_direction(&Vector3::new(0.1, 0.2, 1.0), &Vector3::new(1.0, 2.0, 0.5)).unwrap();
        let l1 = Line::from_point_direction(&Vector3::new(-0.1, 0.3, 0.9), &Vector3::new(-1.0, 0.4, 0.1)).unwrap();
        LegLines {
            state_stamp_ns: 42,
            legs: [
                LegEstimate { line_c: l0, valid: true, residual_px: 0.25, points: 40 },
                LegEstimate { line_c: l1, valid: true, residual_px: 0.5, points: 38 },
            ],
            end_effector_b: Some(Vector3::new(0.01, 0.2, 0.0)),
        }
    }

    #[test]
    fn lines_survive_encoding() {
        let s = LinesSample::from_lines(&lines(), 9, 100, 150);
        assert_eq!(LegLines::try_from(&s), Ok(lines()));
    }

    #[test]
    fn invalid_leg_keeps_its_prediction_and_has_no_residual() {
        let mut l = lines();
        l.legs[1] = LegEstimate { valid: false, residual_px: f64::NAN, points: 0, ..l.legs[1] };
        l.end_effector_b = None;
        let decoded = LegLines::try_from(&LinesSample::from_lines(&l, 0, 0, 0)).unwrap();
        assert!(!decoded.legs[1].valid && decoded.legs[1].residual_px.is_nan());
        assert_eq!(decoded.legs[1].line_c, l.legs[1].line_c);
        assert_eq!(decoded.end_effector_b, None);
    }

    #[test]
    fn non_plucker_line_is_rejected() {
        let mut s = LinesSample::from_lines(&lines(), 0, 0, 0);
        s.legs[0].u = [2.0, 0.0, 0.0];
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::NotUnitDirection { leg: 0, .. })));
        let mut s = LinesSample::from_lines(&lines(), 0, 0, 0);
        s.legs[1].h = s.legs[1].u;
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::NotPlucker { leg: 1, .. })));
    }

    #[test]
    fn garbage_flags_and_residuals_are_rejected() {
        let mut s = LinesSample::from_lines(&lines(), 0, 0, 0);
        s.legs[0].valid = 7;
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::BadFlag { value: 7, .. })));
        let mut s = LinesSample::from_lines(&lines(), 0, 0, 0);
        s.legs[0].residual_px = f64::NAN;
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::BadResidual { leg: 0, .. })));
        let mut s = LinesSample::from_lines(&lines(), 0, 0, 0);
        s.end_effector_b[2] = f64::INFINITY;
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::NonFinite { .. })));
    }

    #[test]
    fn estimate_must_not_end_before_it_starts() {
        let s = LinesSample::from_lines(&lines(), 0, 10, 5);
        assert!(matches!(LegLines::try_from(&s), Err(DecodeError::TimeOrder { .. })));
    }
}
