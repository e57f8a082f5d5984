//! The per-leg values every robot's stages pass each other: a leg's measured
//! image edges and its estimated line. Each robot's own stage values (its
//! joints, its observation and estimate of all its legs) are built from these
//! in the `robots` crate. Plain data, no behaviour.

use nalgebra::Vector3;

use crate::Line;

/// The two measured image edges of one leg, as pixel lines `ℓ_p` normalised so
/// that `(ℓ_p0, ℓ_p1)` is a unit vector and oriented so the leg lies on the
/// negative side (`ℓ_pᵀ (u, v, 1) < 0` on the leg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegEdges {
    pub edges_px: [Vector3<f64>; 2],
    /// RMS distance of the edge points to the fitted lines (px); 0 for exact edges.
    pub residual_px: f64,
    /// Edge points used in the fit (0 for edges that are not from an image).
    pub points: u32,
}

/// One leg's estimated line (camera frame) and how much to trust it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegEstimate {
    pub line_c: Line,
    pub valid: bool,
    pub residual_px: f64,
    pub points: u32,
}
