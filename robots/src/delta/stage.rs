//! The Delta's stage values (plant → camera → estimator → controller →
//! plant). Plain data, no behaviour: [`super::wire`] maps them to the wire's
//! samples. Every value carries the stamp of the plant state it derives
//! from, so latency can be measured end to end.

use nalgebra::Vector3;

use kinematics::stage::{LegEdges, LegEstimate};

use super::model::ARMS;

/// What the plant publishes at each tick: its three actuated joint angles
/// (encoders). The platform point follows from them (forward kinematics in
/// the plant's assembly mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaState {
    /// Stamp of this state (ns of the run's clock).
    pub stamp_ns: u64,
    /// Upper-arm angles `θ_i` below the horizontal (rad).
    pub q: Vector3<f64>,
    /// Joint velocities actually applied during the last step (rad/s).
    pub qdot: Vector3<f64>,
}

/// What the camera delivers per frame: each forearm's two image edges, or
/// `None` when it is out of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaObservation {
    pub state_stamp_ns: u64,
    pub forearms: [Option<LegEdges>; ARMS],
}

/// What the estimator publishes: each forearm's line (camera frame) and,
/// when all three are measured, the platform point they give (base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaLines {
    pub state_stamp_ns: u64,
    pub forearms: [LegEstimate; ARMS],
    pub platform_b: Option<Vector3<f64>>,
}

impl DeltaLines {
    pub fn all_valid(&self) -> bool {
        self.forearms.iter().all(|l| l.valid)
    }
}

/// What the controller publishes: joint velocities to hold until the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaCommand {
    pub state_stamp_ns: u64,
    pub qdot: Vector3<f64>,
}

impl DeltaCommand {
    pub fn zero(state_stamp_ns: u64) -> Self {
        Self { state_stamp_ns, qdot: Vector3::zeros() }
    }
}
