//! The five-bar's stage values (plant → camera → estimator → controller →
//! plant). Plain data, no behaviour: [`super::wire`] maps them to the wire's
//! samples, the lockstep runner passes them by reference. Every value carries
//! the stamp of the plant state it derives from, so latency can be measured
//! end to end.

use nalgebra::{Vector2, Vector3};

use kinematics::stage::{LegEdges, LegEstimate};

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

/// What the camera stage delivers per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeObservation {
    pub state_stamp_ns: u64,
    /// Per leg: its edges, or `None` when the leg is out of view or hidden.
    pub legs: [Option<LegEdges>; FIVEBAR_LEGS],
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
