//! MEPaM's stage values: what its plant, camera, estimator and controller
//! pass each other (the robot-blind ones, `LegEdges`, are `kinematics::stage`'s).

use kinematics::stage::LegEdges;
use kinematics::Line;
use nalgebra::Vector6;

use super::model::{Pose, ARMS};

/// What the MEPaM plant publishes at each tick: its joint positions (encoders).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamPlantState {
    /// Stamp of this state (ns of the run's clock).
    pub stamp_ns: u64,
    /// `q = (θ_1a, θ_1b, θ_2a, θ_2b, θ_3a, θ_3b)` (rad).
    pub q: Vector6<f64>,
    /// Joint velocities actually applied during the last step (rad/s).
    pub qdot: Vector6<f64>,
}

/// MEPaM joint velocities to hold until the next command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamJointCommand {
    pub state_stamp_ns: u64,
    /// `q̇` (rad/s), ordered like `q`.
    pub qdot: Vector6<f64>,
}

impl MepamJointCommand {
    pub fn zero(state_stamp_ns: u64) -> Self {
        Self { state_stamp_ns, qdot: Vector6::zeros() }
    }
}

/// A MEPaM plant state with the simulation's ground truth: the platform
/// pose the plant tracks (the joints do not fix it). Only the simulated
/// camera and the recorder read the pose; the controller sees the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamTrueState {
    pub state: MepamPlantState,
    pub true_pose: Pose,
}

/// What the MEPaM camera stage delivers per frame without an image: per
/// rod its two edges, or `None` when out of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamObservation {
    pub state_stamp_ns: u64,
    pub rods: [Option<LegEdges>; ARMS],
}

/// What the MEPaM estimator publishes: the rods' lines (camera frame) and
/// the pose they give. `pose` is `None` when the estimate failed (the lines
/// are then the prediction and the controller commands zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamLines {
    pub state_stamp_ns: u64,
    pub lines_c: [Line; ARMS],
    pub pose: Option<Pose>,
    /// RMS edge-fit residual over the rods (px; 0 for exact edges, NaN without an estimate).
    pub residual_px: f64,
}
