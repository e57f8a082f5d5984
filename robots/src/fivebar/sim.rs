//! The five-bar's plant ([`crate::integrate::Plant`]): its two actuated
//! joints fix the end effector; the plant keeps the assembly mode the true
//! robot is built in and refuses joints the distal links cannot close at.

use std::fmt;

use crate::fivebar::model::FiveBar;
use crate::integrate::{self, Assembly};
use kinematics::GeometryError;
use nalgebra::Vector2;

/// The simulated five-bar.
pub type Plant = integrate::Plant<FiveBar, 2>;
/// Why the plant refused a start, a step or a state.
pub type PlantError = integrate::PlantError<FiveBar, 2>;

impl Assembly<2> for FiveBar {
    type Pose = ();

    fn assemble(&self, q: &Vector2<f64>, (): &()) -> Result<(), GeometryError> {
        self.fk(q).map(drop)
    }

    fn refused_command(qdot: &[f64; 2], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "command contains a non-finite joint velocity ({}, {}) rad/s", qdot[0], qdot[1])
    }

    fn refused_joints(q: &[f64; 2], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the step would take the robot where it cannot be assembled; stopped at q = ({:.6}, {:.6}) rad",
            q[0], q[1]
        )
    }
}

impl Plant {
    /// Ground truth: the end effector in the plant's assembly mode.
    pub fn end_effector(&self) -> Vector2<f64> {
        // the plant only ever keeps assemblable joint positions
        self.assembly().fk(&self.state().q).unwrap_or(Vector2::new(f64::NAN, f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Refusal;
    use crate::stage::{JointCommand, JointState};
    use plant::PlantStage;

    const ACTUATORS: plant::Actuators =
        plant::Actuators { max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 1 };

    fn c0_q() -> Vector2<f64> {
        FiveBar::thesis().ik(&Vector2::new(0.0, 0.196)).unwrap()
    }

    fn plant() -> Plant {
        Plant::new(FiveBar::thesis(), ACTUATORS, c0_q()).unwrap()
    }

    #[test]
    fn resume_takes_a_published_state_at_rest_and_refuses_an_unassemblable_one() {
        let mut moved = plant();
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(0.3, -0.2) };
        for k in 1..=50 {
            moved.step(&cmd, 0.001, k * 1_000_000).unwrap();
        }
        let mut fresh = plant();
        fresh.resume(&moved.state()).unwrap();
        assert_eq!((fresh.state().q, fresh.state().stamp_ns), (moved.state().q, moved.state().stamp_ns));
        assert_eq!(fresh.state().qdot, Vector2::zeros());
        assert_eq!(fresh.end_effector(), moved.end_effector());
        // B1 straight up, B2 straight down: 0.81 m apart, the distal legs reach 0.70
        let apart =
            JointState { q: Vector2::new(std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2), ..moved.state() };
        let e = fresh.resume(&apart).unwrap_err();
        assert!(matches!(e.refusal, Refusal::NotAssemblable { .. }), "{e:?}");
        assert!(
            e.to_string().starts_with(
                "the step would take the robot where it cannot be assembled; stopped at q = (1.570796, -1.570796) rad: "
            ),
            "{e}"
        );
        assert_eq!(fresh.state().q, moved.state().q, "a refused state changes nothing");
    }

    #[test]
    fn keeps_its_assembly_mode_and_refuses_to_disassemble() {
        let mut p = plant();
        assert_eq!(
            p.assembly().assembly_mode_of(&p.state().q, &p.end_effector()),
            crate::fivebar::model::AssemblyMode::Below
        );
        // open the elbows until the distal links cannot close
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(2.0, -2.0) };
        let mut refused = false;
        for k in 0..2000 {
            if p.step(&cmd, 0.001, k).is_err() {
                refused = true;
                break;
            }
        }
        assert!(refused);
        assert!(p.assembly().fk(&p.state().q).is_ok());
        assert_eq!(p.state().qdot, Vector2::zeros());
    }

    #[test]
    fn a_non_finite_command_reads_as_the_five_bar_s() {
        let e = plant().step(&JointCommand { state_stamp_ns: 0, qdot: Vector2::new(f64::NAN, 0.5) }, 0.001, 1);
        assert_eq!(e.unwrap_err().to_string(), "command contains a non-finite joint velocity (NaN, 0.5) rad/s");
    }
}
