//! The one stage vocabulary every robot uses, generic over its joint count
//! `J` and observed-leg count `L`, and its wire codecs, written once.
//!
//! Plant → camera → estimator → controller → plant pass [`JointState`],
//! [`Edges`], [`Lines`] and [`JointCommand`]. Every value carries the stamp
//! of the plant state it derives from, so the real-time mode measures
//! latency end to end with the same types. A robot names its sizes
//! ([`Sizes`]: `Sizes<2, 2>` for the five-bar) and writes no stage value
//! type and no codec; the decoders check the robot id, the counts, the
//! finiteness of every value and the robot's [`Monitor`] rule.

use std::fmt::Debug;

use kinematics::stage::{LegEdges, LegEstimate};
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::{SVector, Vector3};

/// What the plant publishes at each tick: its joint positions (encoders)
/// and, for a robot whose joints do not fix its pose, the simulation's true
/// pose (ground truth for the simulated camera and the recorder only; the
/// controller reads the joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState<const J: usize> {
    /// Stamp of this state (ns of the run's clock).
    pub stamp_ns: u64,
    /// Actuated joint positions (rad).
    pub q: SVector<f64, J>,
    /// Joint velocities actually applied during the last step (rad/s).
    pub qdot: SVector<f64, J>,
    /// The true pose in the robot's six pose numbers, where it has one.
    pub true_pose: Option<[f64; 6]>,
}

impl<const J: usize> JointState<J> {
    /// A state whose joints fix the robot (no true pose).
    pub fn new(stamp_ns: u64, q: SVector<f64, J>, qdot: SVector<f64, J>) -> Self {
        Self { stamp_ns, q, qdot, true_pose: None }
    }
}

/// What the camera stage delivers per frame: per observed leg its two image
/// edges, or `None` when the leg is out of view or hidden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edges<const L: usize> {
    pub state_stamp_ns: u64,
    pub legs: [Option<LegEdges>; L],
}

/// What the estimator publishes: each observed leg's line (camera frame,
/// with its validity and fit quality) and, for monitoring, the point
/// (base frame) and pose they give.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lines<const L: usize> {
    pub state_stamp_ns: u64,
    pub legs: [LegEstimate; L],
    /// The end effector or platform point the lines give (base frame).
    pub point_b: Option<Vector3<f64>>,
    /// The pose they give, for a robot whose point does not fix it.
    pub pose: Option<[f64; 6]>,
}

impl<const L: usize> Lines<L> {
    /// Whether every observed leg was measured.
    pub fn all_valid(&self) -> bool {
        self.legs.iter().all(|l| l.valid)
    }
}

/// What the controller publishes: joint velocities to hold until the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand<const J: usize> {
    pub state_stamp_ns: u64,
    pub qdot: SVector<f64, J>,
}

impl<const J: usize> JointCommand<J> {
    pub fn zero(state_stamp_ns: u64) -> Self {
        Self { state_stamp_ns, qdot: SVector::zeros() }
    }
}

/// What a robot's lines carry for monitoring, checked on decoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Monitor {
    /// A point, only when every leg was measured (it may still be missing:
    /// two parallel lines meet nowhere); never a pose.
    Point,
    /// A point exactly when every leg was measured; never a pose.
    PointWhenValid,
    /// A pose (and its position as the point) exactly when every leg was
    /// measured.
    Pose,
}

/// The stage value types of a robot with `J` joints and `L` observed legs.
/// A robot names one (`type Sizes = Sizes<3, 3>;`); the generic code reaches
/// its values through [`Vocabulary`].
#[derive(Debug, Clone, Copy)]
pub struct Sizes<const J: usize, const L: usize>;

/// The stage values and their codecs, as the generic code sees them.
pub trait Vocabulary: 'static {
    const JOINTS: usize;
    const LEGS: usize;
    type State: Copy + Debug + PartialEq + Send + Sync + 'static;
    type Edges: Copy + Debug + PartialEq + Send + Sync + 'static;
    type Lines: Copy + Debug + PartialEq + Send + Sync + 'static;
    type Command: Copy + Debug + PartialEq + Send + Sync + 'static;

    fn state_stamp_ns(s: &Self::State) -> u64;
    fn q(s: &Self::State) -> &[f64];
    fn qdot(s: &Self::State) -> &[f64];
    fn true_pose(s: &Self::State) -> Option<[f64; 6]>;
    fn edges_stamp_ns(e: &Self::Edges) -> u64;
    fn lines_stamp_ns(l: &Self::Lines) -> u64;
    fn lines_valid(l: &Self::Lines) -> bool;
    fn point_b(l: &Self::Lines) -> Option<Vector3<f64>>;
    fn pose(l: &Self::Lines) -> Option<[f64; 6]>;
    fn command_stamp_ns(c: &Self::Command) -> u64;
    fn command_qdot(c: &Self::Command) -> &[f64];
    fn zero_command(state_stamp_ns: u64) -> Self::Command;

    fn encode_state(s: &Self::State, sequence: u64, robot: u32) -> StateSample;
    /// `true_pose`: whether this robot's states carry one (they must).
    fn decode_state(w: &StateSample, robot: u32, true_pose: bool) -> Result<Self::State, DecodeError>;
    fn encode_edges(e: &Self::Edges, sequence: u64, start_ns: u64, end_ns: u64, robot: u32) -> EdgesSample;
    fn decode_edges(w: &EdgesSample, robot: u32) -> Result<Self::Edges, DecodeError>;
    fn encode_lines(l: &Self::Lines, sequence: u64, start_ns: u64, end_ns: u64, robot: u32) -> LinesSample;
    fn decode_lines(w: &LinesSample, robot: u32, monitor: Monitor) -> Result<Self::Lines, DecodeError>;
    fn encode_command(c: &Self::Command, sequence: u64, issued_ns: u64, robot: u32) -> CommandSample;
    fn decode_command(w: &CommandSample, robot: u32) -> Result<Self::Command, DecodeError>;
}

fn wrong(field: &'static str, expected: bool, found: bool) -> DecodeError {
    DecodeError::WrongCount { field, expected: usize::from(expected), found: u32::from(found) }
}

impl<const J: usize, const L: usize> Vocabulary for Sizes<J, L> {
    const JOINTS: usize = J;
    const LEGS: usize = L;
    type State = JointState<J>;
    type Edges = Edges<L>;
    type Lines = Lines<L>;
    type Command = JointCommand<J>;

    fn state_stamp_ns(s: &JointState<J>) -> u64 {
        s.stamp_ns
    }
    fn q(s: &JointState<J>) -> &[f64] {
        s.q.as_slice()
    }
    fn qdot(s: &JointState<J>) -> &[f64] {
        s.qdot.as_slice()
    }
    fn true_pose(s: &JointState<J>) -> Option<[f64; 6]> {
        s.true_pose
    }
    fn edges_stamp_ns(e: &Edges<L>) -> u64 {
        e.state_stamp_ns
    }
    fn lines_stamp_ns(l: &Lines<L>) -> u64 {
        l.state_stamp_ns
    }
    fn lines_valid(l: &Lines<L>) -> bool {
        l.all_valid()
    }
    fn point_b(l: &Lines<L>) -> Option<Vector3<f64>> {
        l.point_b
    }
    fn pose(l: &Lines<L>) -> Option<[f64; 6]> {
        l.pose
    }
    fn command_stamp_ns(c: &JointCommand<J>) -> u64 {
        c.state_stamp_ns
    }
    fn command_qdot(c: &JointCommand<J>) -> &[f64] {
        c.qdot.as_slice()
    }
    fn zero_command(state_stamp_ns: u64) -> JointCommand<J> {
        JointCommand::zero(state_stamp_ns)
    }

    fn encode_state(s: &JointState<J>, sequence: u64, robot: u32) -> StateSample {
        let pose = s.true_pose;
        StateSample::from_joints(s.stamp_ns, sequence, s.q.as_slice(), s.qdot.as_slice(), pose.as_ref().map(|p| &p[..]))
            .with_robot(robot)
    }

    fn decode_state(w: &StateSample, robot: u32, true_pose: bool) -> Result<JointState<J>, DecodeError> {
        w.check_robot(robot)?;
        let (q, qdot, pose) = w.decode_joints::<J>(true_pose)?;
        Ok(JointState { stamp_ns: w.stamp_ns, q: SVector::from(q), qdot: SVector::from(qdot), true_pose: pose })
    }

    fn encode_edges(e: &Edges<L>, sequence: u64, start_ns: u64, end_ns: u64, robot: u32) -> EdgesSample {
        EdgesSample::from_legs(e.state_stamp_ns, &e.legs, sequence, start_ns, end_ns).with_robot(robot)
    }

    fn decode_edges(w: &EdgesSample, robot: u32) -> Result<Edges<L>, DecodeError> {
        w.check_robot(robot)?;
        Ok(Edges { state_stamp_ns: w.state_stamp_ns, legs: w.decode_legs::<L>()? })
    }

    fn encode_lines(l: &Lines<L>, sequence: u64, start_ns: u64, end_ns: u64, robot: u32) -> LinesSample {
        let point = l.point_b.map(Into::into);
        LinesSample::from_legs(l.state_stamp_ns, sequence, (start_ns, end_ns), &l.legs, point, l.pose).with_robot(robot)
    }

    fn decode_lines(w: &LinesSample, robot: u32, monitor: Monitor) -> Result<Lines<L>, DecodeError> {
        w.check_robot(robot)?;
        let legs = w.decode_legs::<L>()?;
        let point_b = w.decode_end_effector()?;
        let pose = w.decode_pose()?;
        let valid = legs.iter().all(|l| l.valid);
        let with_pose = monitor == Monitor::Pose;
        if pose.is_some() != (with_pose && valid) {
            return Err(wrong("lines.has_pose", with_pose && valid, pose.is_some()));
        }
        match monitor {
            Monitor::Point if point_b.is_some() && !valid => return Err(wrong("lines.has_end_effector", false, true)),
            Monitor::PointWhenValid | Monitor::Pose if point_b.is_some() != valid => {
                return Err(wrong("lines.has_end_effector", valid, point_b.is_some()))
            }
            _ => {}
        }
        if let (Some(p), Some(x)) = (pose, point_b) {
            if x != Vector3::new(p[0], p[1], p[2]) {
                return Err(DecodeError::WrongCount { field: "lines.end_effector_b", expected: 3, found: 0 });
            }
        }
        Ok(Lines { state_stamp_ns: w.state_stamp_ns, legs, point_b, pose })
    }

    fn encode_command(c: &JointCommand<J>, sequence: u64, issued_ns: u64, robot: u32) -> CommandSample {
        CommandSample::from_joints(c.state_stamp_ns, sequence, issued_ns, c.qdot.as_slice()).with_robot(robot)
    }

    fn decode_command(w: &CommandSample, robot: u32) -> Result<JointCommand<J>, DecodeError> {
        w.check_robot(robot)?;
        Ok(JointCommand { state_stamp_ns: w.state_stamp_ns, qdot: SVector::from(w.decode_joints::<J>()?) })
    }
}

#[cfg(test)]
#[path = "stage_tests.rs"]
mod tests;
