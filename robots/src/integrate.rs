//! The simulated plant of every robot ([`Plant`]): integrates its actuated
//! joints from velocity commands at a fixed step (zero-order hold) through
//! its [`Actuators`] (speed clamp, optional exact first-order lag,
//! substeps), refuses a non-finite command, refuses a step that would take
//! the robot where it cannot be assembled (the joints stay, the velocity is
//! zero), and resumes at rest at a state it published. It holds its own
//! *true* robot, separate from the controller's model (so a scenario can
//! set a calibration error).
//!
//! What the robot says is its [`Assembly`]: whether joints `q` can be
//! assembled, and where its joints do not fix its pose, the pose it tracks
//! from the previous one.

use std::fmt;
use std::marker::PhantomData;

use kinematics::GeometryError;
use nalgebra::SVector;
use plant::Actuators;

use crate::stage::{JointCommand, JointState};

/// What a plant keeps of its robot besides the joints, and how a state
/// carries it: `()` for a robot whose joints fix its pose.
pub trait Tracked: Copy + Send + 'static {
    /// The true pose a published state carries.
    fn to_state(&self) -> Option<[f64; 6]>;
    /// The pose a published state's true pose gives; `None` where it lacks one.
    fn from_state(true_pose: Option<[f64; 6]>) -> Option<Self>;
}

impl Tracked for () {
    fn to_state(&self) -> Option<[f64; 6]> {
        None
    }

    fn from_state(_: Option<[f64; 6]>) -> Option<Self> {
        Some(())
    }
}

/// A true robot with `J` actuated joints, as its plant needs it.
pub trait Assembly<const J: usize>: Send + 'static {
    /// What the plant tracks ([`Tracked`]).
    type Pose: Tracked;
    /// Whether the robot is assembled after every substep (a pose tracked
    /// from the previous one follows the joints in small steps) rather than
    /// once at the end of a step.
    const EVERY_SUBSTEP: bool = false;

    /// The robot at joints `q`, in the assembly mode of `previous`; an error
    /// where it cannot be assembled there.
    fn assemble(&self, q: &SVector<f64, J>, previous: &Self::Pose) -> Result<Self::Pose, GeometryError>;

    /// How a refused non-finite command `qdot` reads.
    fn refused_command(qdot: &[f64; J], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "command contains a non-finite joint velocity {qdot:?} rad/s")
    }

    /// How a refusal to leave (or take) joints `q` reads, before its cause.
    fn refused_joints(q: &[f64; J], f: &mut fmt::Formatter<'_>) -> fmt::Result;
}

/// What a plant refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal<const J: usize> {
    /// A command with a non-finite joint velocity.
    NonFiniteCommand { qdot: [f64; J] },
    /// A step (or a state) the robot cannot be assembled at; `q` where it stays.
    NotAssemblable { q: [f64; J], source: GeometryError },
    /// A start the plant's robot cannot reach.
    Start { source: GeometryError },
    /// An actuator parameter out of range.
    Config { what: &'static str, value: f64 },
}

/// Why a plant refused a start, a step or a state, in its robot's words
/// ([`Assembly::refused_command`], [`Assembly::refused_joints`]).
#[derive(Clone, PartialEq)]
pub struct PlantError<A, const J: usize> {
    pub refusal: Refusal<J>,
    words: PhantomData<fn() -> A>,
}

impl<A, const J: usize> From<Refusal<J>> for PlantError<A, J> {
    fn from(refusal: Refusal<J>) -> Self {
        Self { refusal, words: PhantomData }
    }
}

impl<A, const J: usize> fmt::Debug for PlantError<A, J> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.refusal.fmt(f)
    }
}

impl<A: Assembly<J>, const J: usize> fmt::Display for PlantError<A, J> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.refusal {
            Refusal::NonFiniteCommand { qdot } => A::refused_command(qdot, f),
            Refusal::NotAssemblable { q, source } => {
                A::refused_joints(q, f)?;
                write!(f, ": {source}")
            }
            Refusal::Start { source } => write!(f, "the start pose is not reachable by the plant's robot: {source}"),
            Refusal::Config { what, value } => write!(f, "invalid plant configuration: {what} = {value}"),
        }
    }
}

impl<A: Assembly<J>, const J: usize> std::error::Error for PlantError<A, J> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.refusal {
            Refusal::NotAssemblable { source, .. } | Refusal::Start { source } => Some(source),
            _ => None,
        }
    }
}

/// A robot's simulated plant: its true robot, its actuators, its joints,
/// their velocities, the pose it tracks and the stamp of its state.
#[derive(Debug, Clone)]
pub struct Plant<A: Assembly<J>, const J: usize> {
    assembly: A,
    actuators: Actuators,
    q: SVector<f64, J>,
    qdot: SVector<f64, J>,
    pose: A::Pose,
    stamp_ns: u64,
}

impl<A: Assembly<J>, const J: usize> Plant<A, J> {
    /// A plant at rest at the joints and pose `start` finds on the robot,
    /// once the actuators are checked.
    pub fn start(
        assembly: A,
        actuators: Actuators,
        start: impl FnOnce(&A) -> Result<(SVector<f64, J>, A::Pose), PlantError<A, J>>,
    ) -> Result<Self, PlantError<A, J>> {
        actuators.check().map_err(|(what, value)| Refusal::Config { what, value })?;
        let (q, pose) = start(&assembly)?;
        Ok(Self { assembly, actuators, q, qdot: SVector::zeros(), pose, stamp_ns: 0 })
    }

    /// The state to publish: the joints, with the true pose where the plant tracks one.
    pub fn state(&self) -> JointState<J> {
        JointState { true_pose: self.pose.to_state(), ..JointState::new(self.stamp_ns, self.q, self.qdot) }
    }

    /// The true robot.
    pub fn assembly(&self) -> &A {
        &self.assembly
    }

    /// Ground truth: the pose the plant tracks, in the assembly mode it started in.
    pub fn pose(&self) -> &A::Pose {
        &self.pose
    }

    /// Advance by `dt_s` holding `command` (zero-order hold). A step that
    /// would leave the assemblable set is refused: the joints (and the pose)
    /// stay where they were and the velocity is zero.
    pub fn step(&mut self, command: &JointCommand<J>, dt_s: f64, stamp_ns: u64) -> Result<(), PlantError<A, J>> {
        let cmd = command.qdot;
        self.stamp_ns = stamp_ns;
        if !cmd.iter().all(|v| v.is_finite()) {
            self.qdot = SVector::zeros();
            return Err(Refusal::NonFiniteCommand { qdot: cmd.into() }.into());
        }
        let actuators = self.actuators;
        let (target, h) = (actuators.target(&cmd), actuators.substep_s(dt_s));
        let (mut q, mut qdot, mut pose) = (self.q, self.qdot, self.pose);
        for k in 1..=actuators.substeps {
            (q, qdot) = actuators.substep((q, qdot), &target, h);
            if A::EVERY_SUBSTEP || k == actuators.substeps {
                match self.assembly.assemble(&q, &pose) {
                    Ok(p) => pose = p,
                    Err(source) => {
                        self.qdot = SVector::zeros();
                        return Err(Refusal::NotAssemblable { q: self.q.into(), source }.into());
                    }
                }
            }
        }
        (self.q, self.qdot, self.pose) = (q, qdot, pose);
        Ok(())
    }
}

impl<A: Assembly<J, Pose = ()>, const J: usize> Plant<A, J> {
    /// A plant at rest at joints `q0`, which must be assemblable.
    pub fn new(assembly: A, actuators: Actuators, q0: SVector<f64, J>) -> Result<Self, PlantError<A, J>> {
        Self::start(assembly, actuators, |a| match a.assemble(&q0, &()) {
            Ok(()) => Ok((q0, ())),
            Err(source) => Err(Refusal::NotAssemblable { q: q0.into(), source }.into()),
        })
    }
}

impl<A: Assembly<J>, const J: usize> plant::PlantStage for Plant<A, J> {
    type State = JointState<J>;
    type Command = JointCommand<J>;
    type Error = PlantError<A, J>;

    fn state(&self) -> JointState<J> {
        Plant::state(self)
    }

    fn step(&mut self, command: &JointCommand<J>, dt_s: f64, stamp_ns: u64) -> Result<(), Self::Error> {
        Plant::step(self, command, dt_s, stamp_ns)
    }

    /// The joints (and the true pose) of `state`, checked: the robot
    /// assembled from that pose at those joints.
    fn resume(&mut self, state: &JointState<J>) -> Result<(), Self::Error> {
        let q = state.q;
        let refused = |source| PlantError::from(Refusal::NotAssemblable { q: q.into(), source });
        let from =
            A::Pose::from_state(state.true_pose).ok_or(refused(GeometryError::NotFinite { what: "true pose" }))?;
        let pose = self.assembly.assemble(&q, &from).map_err(refused)?;
        (self.q, self.qdot, self.pose, self.stamp_ns) = (q, SVector::zeros(), pose, state.stamp_ns);
        Ok(())
    }
}

#[cfg(test)]
#[path = "integrate_tests.rs"]
mod tests;
