//! The engine on a toy robot: a point moved directly by its three joints
//! (`p = q`), observed through the two lines from fixed anchors to it. Its
//! `line-joint` uses the lines' interaction matrix by central differences;
//! its other laws command a fixed rate, to test what the engine does with
//! a law's answer.

use super::*;
use kinematics::stage::LegEstimate;
use kinematics::Intrinsics;
use nalgebra::Vector3;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Toy {
    anchors: [Vector3<f64>; 2],
    /// What the direction and line laws command.
    rate: Vector3<f64>,
}

impl ServoModel<2, 3> for Toy {
    type Point = Vector3<f64>;

    fn joints_at(&self, target: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        if target.norm() > 1.0 {
            return Err(GeometryError::Invalid { what: "toy reach", value: target.norm() });
        }
        Ok(*target)
    }

    fn point_at(&self, q: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        Ok(*q)
    }

    fn lines_at(
        &self,
        p: &Vector3<f64>,
        _q: &Vector3<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; 2], GeometryError> {
        let line = |a: &Vector3<f64>| Line::through_points(a, p).map(|l| l.transformed(c_from_b));
        Ok([line(&self.anchors[0])?, line(&self.anchors[1])?])
    }

    fn joint_rate(
        servo: &Servo<Self, 2, 3>,
        q: &Vector3<f64>,
        measured: &[Line; 2],
    ) -> Result<(Vector3<f64>, f64), ControlError> {
        let config = servo.config();
        match config.law {
            Law::Direction | Law::Line => Ok((config.model.rate, 1.0)),
            Law::LineJoint => {
                let h = 1e-7;
                let l = |q: Vector3<f64>| -> SVector<f64, 12> {
                    controller::line_features(&config.model.lines_at(&q, &q, &config.camera.c_from_b).unwrap())
                };
                let l_q = SMatrix::<f64, 12, 3>::from_fn(|r, c| {
                    let d = Vector3::ith(c, h);
                    (l(q + d) - l(q - d))[r] / (2.0 * h)
                });
                servo.line_joint_rate(q, measured, l_q)
            }
        }
    }
}

/// Looking at the toy from the side and above.
fn cam() -> CameraModel {
    let (at, look) = (Vector3::new(0.6, -0.8, 0.9), Vector3::new(-0.6, 0.8, -0.8));
    CameraModel::from_axes(Intrinsics::centred(800, 600, 700.0, 700.0), &at, &Vector3::new(0.8, 0.6, 0.0), &look)
        .unwrap()
}

fn toy(rate: Vector3<f64>) -> Toy {
    Toy { anchors: [Vector3::new(-0.3, 0.4, 0.0), Vector3::new(0.3, 0.4, 0.05)], rate }
}

fn servo(law: Law, target: &Vector3<f64>, rate: Vector3<f64>) -> Servo<Toy, 2, 3> {
    let model = toy(rate);
    let config = ServoConfig { law, lambda_per_s: 5.0, max_joint_speed_rad_s: 2.0, model, camera: cam() };
    Servo::new(config, Desired::from_model(&model, &cam(), target).unwrap()).unwrap()
}

/// The same controller on a taught target (no joints to steer towards).
fn taught(s: &Servo<Toy, 2, 3>) -> Servo<Toy, 2, 3> {
    Servo::new(*s.config(), Desired { lines_c: s.desired().lines_c, joints: None }).unwrap()
}

/// The toy's exact lines at `q`, all valid.
fn lines(q: &Vector3<f64>, stamp_ns: u64) -> Lines<2> {
    let lines = toy(Vector3::zeros()).lines_at(q, q, &cam().c_from_b).unwrap();
    let est = |line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 };
    Lines { state_stamp_ns: stamp_ns, legs: lines.map(est), point_b: None, pose: None }
}

fn state(q: Vector3<f64>) -> JointState<3> {
    JointState::new(3, q, Vector3::zeros())
}

#[test]
fn laws_are_named_as_users_write_them() {
    for law in Law::ALL {
        assert_eq!(Law::from_name(law.name()), Some(law));
    }
    assert_eq!(Law::from_name("line-joint"), Some(Law::LineJoint));
    assert_eq!(Law::from_name("pose"), None);
    let s = servo(Law::Direction, &Vector3::zeros(), Vector3::zeros());
    assert_eq!(ControllerStage::law(&s), "direction");
}

#[test]
fn a_command_carries_the_lines_stamp_and_is_saturated_keeping_its_direction() {
    let q = Vector3::new(0.05, 0.0, 0.1);
    let free = servo(Law::Line, &Vector3::zeros(), Vector3::new(0.5, -1.0, 0.25)).step(&state(q), &lines(&q, 9));
    let free = free.unwrap();
    assert_eq!(free.command, JointCommand { state_stamp_ns: 9, qdot: Vector3::new(0.5, -1.0, 0.25) });
    assert!(!free.saturated && free.feature_error == 1.0);
    let fast = servo(Law::Line, &Vector3::zeros(), Vector3::new(4.0, -8.0, 2.0));
    let out = ControllerStage::step(&fast, &state(q), &lines(&q, 9)).unwrap();
    assert!(out.saturated);
    assert_eq!(out.command.qdot, Vector3::new(1.0, -2.0, 0.5));
}

#[test]
fn invalid_legs_non_finite_rates_and_bad_gains_are_errors() {
    let q = Vector3::new(0.05, 0.0, 0.1);
    let s = servo(Law::Line, &Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0));
    let mut invalid = lines(&q, 1);
    invalid.legs[1].valid = false;
    assert_eq!(s.step(&state(q), &invalid), Err(ControlError::LegInvalid { leg: 2 }));
    assert!(ControllerStage::step(&s, &state(q), &invalid).is_none(), "no command");
    let nan = servo(Law::Line, &Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 0.0));
    assert_eq!(nan.step(&state(q), &lines(&q, 1)), Err(ControlError::PseudoInverse("non-finite joint velocity")));
    let mut cfg = *s.config();
    cfg.lambda_per_s = -1.0;
    assert!(matches!(Servo::new(cfg, *s.desired()), Err(ControlError::Config { what: "lambda_per_s", .. })));
    cfg.lambda_per_s = 5.0;
    cfg.max_joint_speed_rad_s = 0.0;
    assert!(matches!(Servo::new(cfg, *s.desired()), Err(ControlError::Config { what: "max_joint_speed_rad_s", .. })));
}

#[test]
fn desired_lines_come_from_the_model_or_from_valid_lines() {
    let target = Vector3::new(0.1, -0.05, 0.2);
    let modelled = Desired::<2, 3>::from_model(&toy(Vector3::zeros()), &cam(), &target).unwrap();
    assert_eq!(modelled.joints, Some(target));
    let taught = Desired::<2, 3>::from_lines(&lines(&target, 0)).unwrap();
    assert_eq!((taught.lines_c, taught.joints), (modelled.lines_c, None));
    let mut one_missing = lines(&target, 0);
    one_missing.legs[0].valid = false;
    assert!(Desired::<2, 3>::from_lines(&one_missing).is_none());
    let far = Desired::<2, 3>::from_model(&toy(Vector3::zeros()), &cam(), &Vector3::new(0.0, 0.0, 2.0));
    assert!(matches!(far, Err(GeometryError::Invalid { what: "toy reach", .. })));
}

#[test]
fn line_joint_servoes_on_the_targets_lines_within_the_saturation_distance_and_steers_beyond() {
    // δ = q̇_max / λ = 0.4: closer than δ in every joint the command is the
    // plain law's on the target's lines, as for a taught target
    let target = Vector3::new(0.0, -0.1, 0.1);
    let s = servo(Law::LineJoint, &target, Vector3::zeros());
    for dq in [[0.39, -0.2, 0.1], [0.0, 0.0, -0.39], [0.0; 3]] {
        let q = target + Vector3::from(dq);
        let (near, plain) = (s.step(&state(q), &lines(&q, 0)), taught(&s).step(&state(q), &lines(&q, 0)));
        assert_eq!(near.unwrap(), plain.unwrap(), "dq = {dq:?}");
    }
    // further away it aims at a sub-goal and reports the error to the target
    let q = target + Vector3::new(0.7, -0.2, 0.1);
    let (near, plain) = (s.step(&state(q), &lines(&q, 0)).unwrap(), taught(&s).step(&state(q), &lines(&q, 0)).unwrap());
    assert_ne!(near.command.qdot, plain.command.qdot);
    assert_eq!(near.feature_error, plain.feature_error);
    let e: SVector<f64, 12> = controller::line_features(&lines(&q, 0).legs.map(|l| l.line_c))
        - controller::line_features(&s.desired().lines_c);
    assert_eq!(near.feature_error, e.norm());
}

#[test]
fn line_joint_brings_the_toy_to_its_target() {
    let target = Vector3::new(0.05, -0.1, 0.15);
    let s = servo(Law::LineJoint, &target, Vector3::zeros());
    let mut q = Vector3::new(-0.5, 0.1, -0.2);
    for _ in 0..3000 {
        q += s.step(&state(q), &lines(&q, 0)).unwrap().command.qdot * 1e-3;
    }
    assert!((q - target).norm() < 1e-6, "{:e}", (q - target).norm());
}
