//! The Delta's plant ([`crate::integrate::Plant`]): its three actuated
//! joints fix the platform point in the assembly mode the true robot is
//! built in, which the plant keeps; it refuses joints the forearms cannot
//! close at.

use std::fmt;

use kinematics::GeometryError;
use nalgebra::Vector3;

use super::model::{AssemblyMode, Delta};
use crate::integrate::{self, Assembly};

/// The true Delta, built in one assembly mode (kept for the whole run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assembled {
    pub robot: Delta,
    pub mode: AssemblyMode,
}

/// The simulated Delta.
pub type Plant = integrate::Plant<Assembled, 3>;
/// Why the plant refused a start, a step or a state.
pub type PlantError = integrate::PlantError<Assembled, 3>;

impl Assembly<3> for Assembled {
    type Pose = ();

    fn assemble(&self, q: &Vector3<f64>, (): &()) -> Result<(), GeometryError> {
        self.robot.fk(q, self.mode).map(drop).map_err(Into::into)
    }

    fn refused_joints(q: &[f64; 3], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the step would take the robot where it cannot be assembled; stopped at θ = {q:.6?} rad")
    }
}

impl Plant {
    /// Ground truth: the platform point in the plant's assembly mode.
    pub fn platform(&self) -> Vector3<f64> {
        // the plant only ever keeps assemblable joint positions
        let Assembled { robot, mode } = self.assembly();
        robot.fk(&self.state().q, *mode).unwrap_or(Vector3::repeat(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Refusal;
    use crate::stage::{JointCommand, JointState};
    use plant::PlantStage;

    fn plant() -> Plant {
        let robot = Delta::default_delta();
        let q0 = robot.ik(&Vector3::new(0.0, 0.0, -0.6)).unwrap();
        let actuators = plant::Actuators { max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 1 };
        Plant::new(Assembled { robot, mode: AssemblyMode::Below }, actuators, q0).unwrap()
    }

    #[test]
    fn resume_takes_a_published_state_at_rest_and_refuses_an_unassemblable_one() {
        let mut moved = plant();
        let c = JointCommand { state_stamp_ns: 0, qdot: Vector3::new(0.3, -0.1, 0.2) };
        for k in 1..=50 {
            moved.step(&c, 1e-3, k * 1_000_000).unwrap();
        }
        let mut fresh = plant();
        fresh.resume(&moved.state()).unwrap();
        assert_eq!((fresh.state().q, fresh.state().stamp_ns), (moved.state().q, moved.state().stamp_ns));
        assert_eq!(fresh.state().qdot, Vector3::zeros());
        assert_eq!(fresh.platform(), moved.platform());
        let bad = JointState { q: Vector3::new(f64::NAN, 0.0, 0.0), ..moved.state() };
        assert!(fresh.resume(&bad).is_err());
        assert_eq!(fresh.state().q, moved.state().q, "a refused state changes nothing");
    }

    #[test]
    fn a_held_command_moves_the_joints_and_the_platform_follows() {
        let mut p = plant();
        let start = p.platform();
        assert!((start - Vector3::new(0.0, 0.0, -0.6)).norm() < 1e-12);
        let c = JointCommand { state_stamp_ns: 0, qdot: Vector3::new(0.1, 0.1, 0.1) };
        for k in 1..=100 {
            p.step(&c, 1e-3, k * 1_000_000).unwrap();
        }
        let s = p.state();
        assert_eq!(s.stamp_ns, 100_000_000);
        assert!((s.q - (plant().state().q + Vector3::repeat(0.01))).norm() < 1e-12);
        // every upper arm lowered equally: the platform moves straight down
        let moved = p.platform() - start;
        assert!(moved.z < -1e-3 && moved.xy().norm() < 1e-12, "{moved:?}");
    }

    #[test]
    fn a_step_out_of_the_assemblable_set_is_refused_in_the_delta_s_words() {
        let mut p = plant();
        let q = p.state().q;
        // θ + (−3, −1, 0) rad: the forearms' sphere centres spread wider than l_b
        let e = p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector3::new(-2.0, -2.0 / 3.0, 0.0) }, 1.5, 1);
        let e = e.unwrap_err();
        assert!(matches!(e.refusal, Refusal::NotAssemblable { .. }), "{e:?}");
        let words = format!(
            "the step would take the robot where it cannot be assembled; stopped at θ = {:.6?} rad: ",
            <[f64; 3]>::from(q)
        );
        assert!(e.to_string().starts_with(&words), "{e}");
        assert_eq!(p.state().q, q);
        let e = p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector3::new(f64::NAN, 0.0, 0.0) }, 1e-3, 2);
        assert_eq!(e.unwrap_err().to_string(), "command contains a non-finite joint velocity [NaN, 0.0, 0.0] rad/s");
    }
}
