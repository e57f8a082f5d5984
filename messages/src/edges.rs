//! Wire type of the edges service: what the exact-edge camera (`ideal`,
//! `thesis-rounding` noise) delivers per state, the two pixel lines of each
//! leg, for the estimator process to turn into leg lines. (With `rendered`
//! noise the camera sends images on the frame topic instead.)
//!
//! Decoding checks that each present leg's pixel lines are finite and
//! normalised as `kinematics::stage::LegEdges` promises (`(ℓ₀, ℓ₁)` a unit
//! vector, within [`EDGE_NORM_TOLERANCE`]), that an absent leg and the
//! unused slots are all zeros, and that the residual is finite and not
//! negative.

use iceoryx2::prelude::*;
use kinematics::nalgebra::Vector3;
use kinematics::stage::LegEdges;

use crate::{check_count, decode_flag, DecodeError, MAX_LEGS};

/// Tolerance on `|(ℓ₀, ℓ₁)| = 1` of a received pixel line.
pub const EDGE_NORM_TOLERANCE: f64 = 1e-9;

/// One leg's two image edges (pixel lines `ℓ_p`) and fit quality.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.LegEdgesWire.v1")]
pub struct LegEdgesWire {
    pub edges_px: [[f64; 3]; 2],
    /// RMS distance of the edge points to the fitted lines (px); 0 for exact edges.
    pub residual_px: f64,
    pub points: u32,
    /// 1: the leg is in view and these are its edges; 0: not seen, all zeros.
    pub present: u32,
}

impl LegEdgesWire {
    const ZERO: Self = Self { edges_px: [[0.0; 3]; 2], residual_px: 0.0, points: 0, present: 0 };
}

/// The camera's per-state output without an image (service [`Topic::Edges`](crate::Topic::Edges)).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.EdgesSample.v2")]
pub struct EdgesSample {
    /// Stamp of the plant state the edges were computed from.
    pub state_stamp_ns: u64,
    pub sequence: u64,
    /// When the camera started and finished this observation (ns of the run's clock).
    pub observe_start_ns: u64,
    pub observe_end_ns: u64,
    /// Used entries of `legs`.
    pub leg_count: u32,
    /// The robot's id, checked on decoding.
    pub robot: u32,
    pub legs: [LegEdgesWire; MAX_LEGS],
}

impl EdgesSample {
    /// The edges of any robot's observed legs (`None`: not seen).
    pub fn from_legs(
        state_stamp_ns: u64,
        observed: &[Option<LegEdges>],
        sequence: u64,
        observe_start_ns: u64,
        observe_end_ns: u64,
    ) -> Self {
        let mut legs = [LegEdgesWire::ZERO; MAX_LEGS];
        for (wire, leg) in legs.iter_mut().zip(observed) {
            if let Some(e) = leg {
                *wire = LegEdgesWire {
                    edges_px: e.edges_px.map(Into::into),
                    residual_px: e.residual_px,
                    points: e.points,
                    present: 1,
                };
            }
        }
        Self {
            state_stamp_ns,
            sequence,
            observe_start_ns,
            observe_end_ns,
            leg_count: observed.len().min(MAX_LEGS) as u32,
            robot: 0,
            legs,
        }
    }

    /// The legs of an `N`-leg robot, every check of the module applied.
    pub fn decode_legs<const N: usize>(&self) -> Result<[Option<LegEdges>; N], DecodeError> {
        let s = self;
        let n = check_count("edges.leg_count", s.leg_count, N)?;
        if s.observe_end_ns < s.observe_start_ns {
            return Err(DecodeError::TimeOrder {
                start_field: "edges.observe_start_ns",
                start_ns: s.observe_start_ns,
                end_field: "edges.observe_end_ns",
                end_ns: s.observe_end_ns,
            });
        }
        for (index, unused) in s.legs.iter().enumerate().skip(n) {
            if *unused != LegEdgesWire::ZERO {
                return Err(DecodeError::UnusedLegNotZero { index });
            }
        }
        let mut legs = [None; N];
        for (leg, (out, wire)) in legs.iter_mut().zip(&s.legs).enumerate() {
            *out = decode_leg(leg, wire)?;
        }
        Ok(legs)
    }
}

fn decode_leg(leg: usize, wire: &LegEdgesWire) -> Result<Option<LegEdges>, DecodeError> {
    if !decode_flag("edges.legs.present", wire.present)? {
        if *wire != LegEdgesWire::ZERO {
            return Err(DecodeError::UnusedLegNotZero { index: leg });
        }
        return Ok(None);
    }
    for (edge, line) in wire.edges_px.iter().enumerate() {
        if let Some((index, &value)) = line.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let field = if edge == 0 { "edges_px[0]" } else { "edges_px[1]" };
            return Err(DecodeError::NonFiniteLeg { leg, field, index, value });
        }
        let norm = line[0].hypot(line[1]);
        if !((norm - 1.0).abs() <= EDGE_NORM_TOLERANCE) {
            return Err(DecodeError::NotNormalisedEdge { leg, edge, norm });
        }
    }
    if !(wire.residual_px >= 0.0 && wire.residual_px.is_finite()) {
        return Err(DecodeError::BadResidual { leg, residual_px: wire.residual_px });
    }
    Ok(Some(LegEdges {
        edges_px: wire.edges_px.map(Vector3::from),
        residual_px: wire.residual_px,
        points: wire.points,
    }))
}

// The layouts have no implicit padding: each size is the sum of its fields.
const _: () = assert!(core::mem::size_of::<LegEdgesWire>() == 6 * 8 + 8 + 4 + 4);
const _: () = assert!(core::mem::size_of::<EdgesSample>() == 4 * 8 + 2 * 4 + MAX_LEGS * 64);

#[cfg(test)]
mod tests {
    use super::*;

    fn legs() -> [Option<LegEdges>; 2] {
        let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
        [Some(LegEdges { edges_px: [e(0.3, -100.0), e(0.31, -120.0)], residual_px: 0.0, points: 0 }), None]
    }

    #[test]
    fn edges_survive_encoding() {
        let s = EdgesSample::from_legs(5, &legs(), 1, 10, 20);
        assert_eq!((s.decode_legs::<2>(), s.state_stamp_ns), (Ok(legs()), 5));
        assert!(matches!(s.decode_legs::<3>(), Err(DecodeError::WrongCount { expected: 3, found: 2, .. })));
    }

    #[test]
    fn garbage_edges_are_rejected() {
        let good = EdgesSample::from_legs(5, &legs(), 1, 10, 20);
        let mut s = good;
        s.legs[0].edges_px[1][2] = f64::NAN;
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::NonFiniteLeg { leg: 0, .. })));
        let mut s = good;
        s.legs[0].edges_px[0][0] *= 2.0;
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::NotNormalisedEdge { leg: 0, edge: 0, .. })));
        let mut s = good;
        s.legs[1].points = 3;
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::UnusedLegNotZero { index: 1 })));
        let mut s = good;
        s.legs[0].present = 2;
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::BadFlag { value: 2, .. })));
        let mut s = good;
        s.legs[0].residual_px = -1.0;
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::BadResidual { leg: 0, .. })));
        let s = EdgesSample { observe_end_ns: 9, ..good };
        assert!(matches!(s.decode_legs::<2>(), Err(DecodeError::TimeOrder { .. })));
    }
}
