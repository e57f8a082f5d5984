//! The simulated MEPaM: six actuated joints `q = (θ_1a, θ_1b, θ_2a, θ_2b,
//! θ_3a, θ_3b)` (thesis 5.3.1, absolute link angles of the three
//! planetary-belt arms), with the five-bar plant's semantics: zero-order hold
//! of the commanded velocities, a per-joint speed clamp, an optional exact
//! first-order actuator lag, substeps, and a step that would take the
//! platform where it cannot be assembled is refused.
//!
//! The joints do not fix the platform: the arm points admit up to four
//! assembly modes (`crate::mepam::model::fk`). The plant keeps the one it
//! started in by tracking its pose: after every substep the forward problem
//! is solved by Newton from the previous pose ([`Mepam::fk_newton`]), or,
//! when Newton fails or jumps, as the mode closest to it
//! ([`Mepam::fk_closest`]). So the plant knows its true pose, which the
//! camera needs to draw it.
//!
//! Holds the *true* robot. Knows nothing of cameras, laws or the
//! controller's model.

use crate::mepam::model::{Mepam, Pose, ARMS};
use kinematics::GeometryError;
use nalgebra::Vector6;

use crate::stage::{JointCommand, JointState};

/// Why the MEPaM plant refused a step or a start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MepamPlantError {
    #[error("command contains a non-finite joint velocity: q̇ = {qdot:?} rad/s")]
    NonFiniteCommand { qdot: [f64; 6] },
    #[error("the platform cannot be assembled there; stopped at q = {q:?} rad: {source}")]
    NotAssemblable { q: [f64; 6], source: GeometryError },
    #[error("the start pose is not reachable by the plant's robot: {source}")]
    Start { source: GeometryError },
    #[error("invalid plant configuration: {what} = {value}")]
    Config { what: &'static str, value: f64 },
}

/// Largest RMS motion of the platform vertices (m) accepted from Newton in
/// one substep; a larger jump is checked against every assembly mode.
const NEWTON_TRUST_M: f64 = 0.005;

/// Static parameters of the simulated MEPaM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamPlantConfig {
    /// The true robot (geometry and elbow branches).
    pub robot: Mepam,
    /// Actuator speed limit per joint (rad/s); commands are clamped to it.
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag time constant (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per `step` call.
    pub substeps: u32,
}

impl MepamPlantConfig {
    /// Its actuators.
    pub fn actuators(&self) -> plant::Actuators {
        plant::Actuators {
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
            actuator_lag_s: self.actuator_lag_s,
            substeps: self.substeps,
        }
    }

    pub fn validate(&self) -> Result<(), MepamPlantError> {
        self.actuators().check().map_err(|(what, value)| MepamPlantError::Config { what, value })
    }
}

/// The simulated MEPaM: joints, their velocities, and the tracked true pose.
#[derive(Debug, Clone)]
pub struct MepamPlant {
    config: MepamPlantConfig,
    q: Vector6<f64>,
    qdot: Vector6<f64>,
    pose: Pose,
    stamp_ns: u64,
}

impl MepamPlant {
    /// A plant with the platform at `start` (its joints from the true robot's
    /// inverse kinematics), at rest.
    pub fn new(config: MepamPlantConfig, start: &Pose) -> Result<Self, MepamPlantError> {
        config.validate()?;
        let robot = &config.robot;
        let ik = robot.ik_full(start).map_err(|source| MepamPlantError::Start { source })?;
        robot.check_slides(&ik.slides_m).map_err(|source| MepamPlantError::Start { source })?;
        Ok(Self { config, q: ik.q, qdot: Vector6::zeros(), pose: *start, stamp_ns: 0 })
    }

    /// The state to publish: the joints with the true pose the plant tracks.
    pub fn state(&self) -> JointState<6> {
        JointState { true_pose: Some(self.pose.to_array()), ..JointState::new(self.stamp_ns, self.q, self.qdot) }
    }

    /// Ground truth: the platform pose, in the assembly mode the plant started in.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    pub fn robot(&self) -> &Mepam {
        &self.config.robot
    }

    /// The platform at joints `q`, in the assembly mode of `previous`; an
    /// error where the platform cannot be assembled or slides off a rod.
    fn track(&self, q: &Vector6<f64>, previous: &Pose) -> Result<Pose, GeometryError> {
        let robot = &self.config.robot;
        let arm_points = robot.arm_points(q)?;
        let prev_v = robot.vertices_b(previous);
        let rms_motion_m = |s: &crate::mepam::model::FkSolution| {
            ((0..ARMS).map(|i| (s.vertices_b[i] - prev_v[i]).norm_squared()).sum::<f64>() / ARMS as f64).sqrt()
        };
        let solution = match robot.fk_newton(&arm_points, previous) {
            Ok(s) if rms_motion_m(&s) <= NEWTON_TRUST_M => s,
            _ => robot.fk_closest(&arm_points, previous)?,
        };
        robot.check_slides(&solution.slides_m)?;
        Ok(solution.pose)
    }

    /// Advance by `dt_s` holding `command` (zero-order hold). A step that
    /// would leave the assemblable set (or push a platform vertex off its
    /// rod) is refused: the joints and the pose stay where they were and the
    /// velocity is zero.
    pub fn step(&mut self, command: &JointCommand<6>, dt_s: f64, stamp_ns: u64) -> Result<(), MepamPlantError> {
        let cmd = command.qdot;
        self.stamp_ns = stamp_ns;
        if !cmd.iter().all(|v| v.is_finite()) {
            self.qdot = Vector6::zeros();
            return Err(MepamPlantError::NonFiniteCommand { qdot: cmd.into() });
        }
        let actuators = self.config.actuators();
        let (target, h) = (actuators.target(&cmd), actuators.substep_s(dt_s));
        let (mut q, mut qdot, mut pose) = (self.q, self.qdot, self.pose);
        for _ in 0..self.config.substeps {
            (q, qdot) = actuators.substep((q, qdot), &target, h);
            match self.track(&q, &pose) {
                Ok(p) => pose = p,
                Err(source) => {
                    self.qdot = Vector6::zeros();
                    return Err(MepamPlantError::NotAssemblable { q: self.q.into(), source });
                }
            }
        }
        (self.q, self.qdot, self.pose) = (q, qdot, pose);
        Ok(())
    }
}

/// As a stage, MEPaM's plant publishes its joints with the true pose it
/// tracks (the simulated camera draws that pose).
impl plant::PlantStage for MepamPlant {
    type State = JointState<6>;
    type Command = JointCommand<6>;
    type Error = MepamPlantError;

    fn state(&self) -> Self::State {
        MepamPlant::state(self)
    }

    fn step(&mut self, command: &JointCommand<6>, dt_s: f64, stamp_ns: u64) -> Result<(), MepamPlantError> {
        MepamPlant::step(self, command, dt_s, stamp_ns)
    }

    /// The joints and the true pose of `s`, checked: the platform tracked
    /// from that pose at those joints must stay where the state says.
    fn resume(&mut self, s: &Self::State) -> Result<(), MepamPlantError> {
        let q = s.q;
        let refused = |source| MepamPlantError::NotAssemblable { q: q.into(), source };
        let from = s.true_pose.map(Pose::from_array).ok_or(refused(GeometryError::NotFinite { what: "true pose" }))?;
        let pose = self.track(&q, &from).map_err(refused)?;
        (self.q, self.qdot, self.pose, self.stamp_ns) = (q, Vector6::zeros(), pose, s.stamp_ns);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
