//! The values that pass between the stages of the loop (plant → camera →
//! estimator → controller → plant). Plain data, no behaviour: the process
//! binaries map them to their shared-memory message types, the lockstep
//! runner passes them by reference. Every value carries the stamp of the plant
//! state it derives from, so latency can be measured end to end.

use nalgebra::{Vector2, Vector3};

use crate::Line;

/// Number of joints and observed legs of the five-bar.
pub const FIVEBAR_LEGS: usize = 2;

/// What the plant publishes at each tick: its joint positions (encoders).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Stamp of this state (ns of the run's clock).
    pub stamp_ns: u64,
    /// Actuated joint positions (rad).
    pub q: Vector2<f64>,
    /// Joint velocities actually applied during the last step (rad/s).
    pub qdot: Vector2<f64>,
}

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

/// What the camera stage delivers per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeObservation {
    pub state_stamp_ns: u64,
    /// Per leg: its edges, or `None` when the leg is out of view or hidden.
    pub legs: [Option<LegEdges>; FIVEBAR_LEGS],
}

/// One leg's estimated line (camera frame) and how much to trust it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegEstimate {
    pub line_c: Line,
    pub valid: bool,
    pub residual_px: f64,
    pub points: u32,
}

/// What the estimator publishes: the leg lines and, for monitoring, the
/// end-effector position they imply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegLines {
    pub state_stamp_ns: u64,
    pub legs: [LegEstimate; FIVEBAR_LEGS],
    /// Intersection of the two leg lines in the base frame, when both are valid.
    pub end_effector_b: Option<Vector3<f64>>,
}

impl LegLines {
    pub fn all_valid(&self) -> bool {
        self.legs.iter().all(|l| l.valid)
    }
}

/// What the controller publishes: joint velocities to hold until the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand {
    pub state_stamp_ns: u64,
    pub qdot: Vector2<f64>,
}

impl JointCommand {
    pub fn zero(state_stamp_ns: u64) -> Self {
        Self { state_stamp_ns, qdot: Vector2::zeros() }
    }
}
