//! The simulated MEPaM ([`crate::integrate::Plant`]): six actuated joints
//! `q = (θ_1a, θ_1b, θ_2a, θ_2b, θ_3a, θ_3b)` (thesis 5.3.1, absolute link
//! angles of the three planetary-belt arms).
//!
//! The joints do not fix the platform: the arm points admit up to four
//! assembly modes (`crate::mepam::model::fk`). The plant keeps the one it
//! started in by tracking its pose: after every substep the forward problem
//! is solved by Newton from the previous pose ([`Mepam::fk_newton`]), or,
//! when Newton fails or jumps, as the mode closest to it
//! ([`Mepam::fk_closest`]). So the plant knows its true pose, which its
//! states carry and the camera draws. A step that would push a platform
//! vertex off its rod is refused too.

use std::fmt;

use crate::integrate::{self, Assembly, Refusal, Tracked};
use crate::mepam::model::{FkSolution, Mepam, Pose, ARMS};
use kinematics::GeometryError;
use nalgebra::Vector6;

/// The simulated MEPaM: joints, their velocities, and the tracked true pose.
pub type MepamPlant = integrate::Plant<Mepam, 6>;
/// Why the MEPaM plant refused a start, a step or a state.
pub type MepamPlantError = integrate::PlantError<Mepam, 6>;

/// Largest RMS motion of the platform vertices (m) accepted from Newton in
/// one substep; a larger jump is checked against every assembly mode.
const NEWTON_TRUST_M: f64 = 0.005;

impl Tracked for Pose {
    fn to_state(&self) -> Option<[f64; 6]> {
        Some(self.to_array())
    }

    fn from_state(true_pose: Option<[f64; 6]>) -> Option<Self> {
        true_pose.map(Pose::from_array)
    }
}

impl Assembly<6> for Mepam {
    type Pose = Pose;
    const EVERY_SUBSTEP: bool = true;

    /// The platform at joints `q`, in the assembly mode of `previous`; an
    /// error where the platform cannot be assembled or slides off a rod.
    fn assemble(&self, q: &Vector6<f64>, previous: &Pose) -> Result<Pose, GeometryError> {
        let arm_points = self.arm_points(q)?;
        let prev_v = self.vertices_b(previous);
        let rms_motion_m = |s: &FkSolution| {
            ((0..ARMS).map(|i| (s.vertices_b[i] - prev_v[i]).norm_squared()).sum::<f64>() / ARMS as f64).sqrt()
        };
        let solution = match self.fk_newton(&arm_points, previous) {
            Ok(s) if rms_motion_m(&s) <= NEWTON_TRUST_M => s,
            _ => self.fk_closest(&arm_points, previous)?,
        };
        self.check_slides(&solution.slides_m)?;
        Ok(solution.pose)
    }

    fn refused_command(qdot: &[f64; 6], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "command contains a non-finite joint velocity: q̇ = {qdot:?} rad/s")
    }

    fn refused_joints(q: &[f64; 6], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the platform cannot be assembled there; stopped at q = {q:?} rad")
    }
}

impl MepamPlant {
    /// A plant with the platform at `start` (its joints from the true robot's
    /// inverse kinematics), at rest.
    pub fn at_pose(robot: Mepam, actuators: plant::Actuators, start: &Pose) -> Result<Self, MepamPlantError> {
        Self::start(robot, actuators, |robot| {
            let refused = |source| MepamPlantError::from(Refusal::Start { source });
            let ik = robot.ik_full(start).map_err(refused)?;
            robot.check_slides(&ik.slides_m).map_err(refused)?;
            Ok((ik.q, *start))
        })
    }
}

#[cfg(test)]
mod tests;
