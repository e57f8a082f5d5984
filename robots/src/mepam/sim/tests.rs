use std::f64::consts::FRAC_PI_4;

use plant::{Actuators, PlantStage};

use super::*;
use crate::stage::JointCommand;

const ACTUATORS: Actuators = Actuators { max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 1 };

fn plant(actuators: Actuators) -> MepamPlant {
    MepamPlant::at_pose(Mepam::thesis(), actuators, &x0()).unwrap()
}

/// Thesis 5.6 start pose X0.
fn x0() -> Pose {
    Pose::new(0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0)
}

fn command(qdot: Vector6<f64>) -> JointCommand<6> {
    JointCommand { state_stamp_ns: 0, qdot }
}

#[test]
fn starts_at_the_inverse_kinematics_of_the_start_pose() {
    let p = plant(ACTUATORS);
    assert_eq!(p.state().q, Mepam::thesis().ik(&x0()).unwrap());
    assert_eq!(p.state().qdot, Vector6::zeros());
    assert_eq!(p.pose(), &x0());
    assert_eq!(p.state().true_pose, Some(x0().to_array()));
    let far = Pose::new(0.0, 0.0, 0.9, 0.0, 0.0, 0.0);
    let e = MepamPlant::at_pose(Mepam::thesis(), ACTUATORS, &far).unwrap_err();
    assert!(matches!(e.refusal, Refusal::Start { .. }), "{e:?}");
    assert!(e.to_string().starts_with("the start pose is not reachable by the plant's robot: "), "{e}");
}

#[test]
fn integrates_a_constant_velocity_exactly_and_tracks_the_pose() {
    let mut p = plant(ACTUATORS);
    let q0 = p.state().q;
    let v = Vector6::new(0.1, -0.2, 0.05, 0.1, -0.1, 0.2);
    for k in 1..=100 {
        p.step(&command(v), 0.001, k * 1_000_000).unwrap();
    }
    assert!((p.state().q - (q0 + v * 0.1)).norm() < 1e-13);
    assert_eq!(p.state().stamp_ns, 100_000_000);
    // the tracked pose is the one whose inverse kinematics gives the joints
    let q_of_pose = p.assembly().ik(p.pose()).unwrap();
    assert!((q_of_pose - p.state().q).norm() < 1e-9, "{}", q_of_pose - p.state().q);
}

#[test]
fn actuator_lag_approaches_the_command_and_substeps_agree() {
    let lagged = Actuators { actuator_lag_s: 0.02, ..ACTUATORS };
    let mut a = plant(lagged);
    let mut b = plant(Actuators { substeps: 10, ..lagged });
    let cmd = command(Vector6::new(0.5, 0.0, 0.0, 0.0, 0.0, 0.0));
    for k in 0..20 {
        a.step(&cmd, 0.001, k).unwrap();
        b.step(&cmd, 0.001, k).unwrap();
    }
    // after one time constant: 1 − e^{-1} of the command
    assert!((a.state().qdot[0] - 0.5 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    assert!((a.state().q - b.state().q).norm() < 1e-14);
    assert!((a.pose().to_vector() - b.pose().to_vector()).norm() < 1e-12);
}

#[test]
fn keeps_its_assembly_mode_when_its_partner_is_near() {
    // the straight joint path from X0 to the joints of X_d1 (thesis 5.6) in
    // 1000 steps ends at X_d1, not at the partner mode of those joints
    let robot = Mepam::thesis();
    let x_d1 = Pose::new(-0.051, -0.016, 0.223, -0.577, 0.022, 0.722);
    let (arm_points, _) = robot.arm_points_of_pose(&x_d1);
    let partner = robot
        .fk_all(&arm_points)
        .unwrap()
        .into_iter()
        .find(|s| s.normal_up() && (s.pose.to_vector() - x_d1.to_vector()).norm() > 1e-3)
        .expect("X_d1 has an upright partner mode");
    assert!((partner.pose.rpy_rad - x_d1.rpy_rad).norm() > 0.1);
    let mut p = plant(ACTUATORS);
    let v = robot.ik(&x_d1).unwrap() - p.state().q;
    assert!(v.amax() < 2.0);
    let mut previous = *p.pose();
    for k in 0..1000 {
        p.step(&command(v), 0.001, k).unwrap();
        let jump = (p.pose().to_vector() - previous.to_vector()).norm();
        assert!(jump < 1e-2, "jump {jump} at tick {k}");
        previous = *p.pose();
    }
    assert!((p.pose().to_vector() - x_d1.to_vector()).norm() < 1e-9, "{}", p.pose().to_vector());
}

#[test]
fn refuses_a_step_that_cannot_be_assembled() {
    let mut p = plant(ACTUATORS);
    // open arm 1 (its two links apart) until the platform cannot follow
    let cmd = command(Vector6::new(-2.0, 2.0, 0.0, 0.0, 0.0, 0.0));
    let mut refused = None;
    for k in 0..3000 {
        if let Err(e) = p.step(&cmd, 0.001, k) {
            refused = Some(e);
            break;
        }
    }
    let e = refused.expect("refused");
    assert!(matches!(e.refusal, Refusal::NotAssemblable { .. }), "{e:?}");
    assert!(e.to_string().starts_with("the platform cannot be assembled there; stopped at q = ["), "{e}");
    assert_eq!(p.state().qdot, Vector6::zeros());
    assert!((p.assembly().ik(p.pose()).unwrap() - p.state().q).norm() < 1e-9);
}

#[test]
fn a_non_finite_command_reads_as_mepam_s() {
    let e = plant(ACTUATORS).step(&command(Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0)), 0.001, 1);
    let words = "command contains a non-finite joint velocity: q̇ = [NaN, 0.0, 0.0, 0.0, 0.0, 0.0] rad/s";
    assert_eq!(e.unwrap_err().to_string(), words);
}

#[test]
fn resume_takes_a_published_state_with_its_pose_at_rest() {
    let mut moved = plant(ACTUATORS);
    let v = Vector6::new(0.1, -0.2, 0.05, 0.1, -0.1, 0.2);
    for k in 1..=100 {
        moved.step(&command(v), 0.001, k * 1_000_000).unwrap();
    }
    let mut fresh = plant(ACTUATORS);
    PlantStage::resume(&mut fresh, &PlantStage::state(&moved)).unwrap();
    assert_eq!(fresh.state().q, moved.state().q);
    assert_eq!(fresh.state().qdot, Vector6::zeros());
    let (a, b) = (fresh.pose(), moved.pose());
    assert!((a.position_m - b.position_m).norm() < 1e-12 && (a.rpy_rad - b.rpy_rad).norm() < 1e-12, "{a:?} vs {b:?}");
    // joints no platform can reach: refused, nothing changes
    let mut far = PlantStage::state(&moved);
    far.q = Vector6::repeat(5.0);
    assert!(PlantStage::resume(&mut fresh, &far).is_err());
    assert_eq!(fresh.state().q, moved.state().q);
}
