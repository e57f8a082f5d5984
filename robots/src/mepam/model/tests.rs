//! Geometry, inverse kinematics, leg lines and first-order kinematics.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector2, Vector3, Vector6};

use super::*;
use kinematics::wrap_angle;
use kinematics::Line;

/// testdata/reference-vectors.json: values computed independently (numpy).
pub(super) fn reference_poses() -> Vec<serde_json::Value> {
    let r: serde_json::Value = serde_json::from_str(include_str!("../../../../testdata/reference-vectors.json"))
        .expect("reference vectors parse");
    r["mepam"]["poses"].as_array().expect("mepam poses").clone()
}

pub(super) fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

/// Thesis 5.6: start pose and the five targets.
pub(super) const X0: [f64; 6] = [0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0];
pub(super) const TARGETS: [[f64; 6]; 5] = [
    [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722],
    [0.052, 0.027, 0.174, -0.888, 0.298, 0.554],
    [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013],
    [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806],
    [0.043, 0.059, 0.259, -1.096, -0.448, -1.200],
];

pub(super) fn pose(v: &[f64; 6]) -> Pose {
    Pose::new(v[0], v[1], v[2], v[3], v[4], v[5])
}

/// Deterministic pseudo-random numbers (64-bit LCG, Knuth's constants).
pub(super) struct Lcg(pub u64);

impl Lcg {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// `count` poses around the thesis workspace where the robot is well
/// conditioned: ik succeeds, slides on the rods, arms and platform away from
/// singularities.
pub(super) fn random_poses(seed: u64, count: usize) -> Vec<Pose> {
    let m = Mepam::thesis();
    let mut rng = Lcg(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let p = Pose::new(
            rng.uniform(-0.06, 0.06),
            rng.uniform(-0.06, 0.06),
            rng.uniform(0.15, 0.33),
            rng.uniform(-FRAC_PI_4 - 0.6, -FRAC_PI_4 + 0.6),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-1.2, 1.2),
        );
        let Ok(ik) = m.ik_full(&p) else { continue };
        let serial_ok = Mepam::serial_singularity(&ik.q).iter().all(|s| s.abs() > 0.05);
        if serial_ok && m.check_slides(&ik.slides_m).is_ok() && m.parallel_singularity(&p).abs() > 0.05 {
            out.push(p);
        }
    }
    out
}

#[test]
fn frames_follow_the_layout() {
    let g = MepamGeometry::thesis();
    // frame 1 is the thesis's ¹₀T = [[0,1,0,0],[−1,0,0,r],[0,0,1,0]] (eq. 5.23)
    let t = g.arms[0].b_from_plane().inverse().to_homogeneous();
    let expected =
        nalgebra::Matrix4::new(0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.165, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    assert!((t - expected).norm() < 1e-15, "{t}");
    for arm in &g.arms {
        let r = arm.rotation_b_from_plane();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        assert!((arm.normal_b() + arm.origin_b() / arm.plane_radius_m).norm() < 1e-15);
        let p = Vector3::new(0.1, -0.2, 0.3);
        assert!((arm.from_plane(&arm.to_plane(&p)) - p).norm() < 1e-15);
        let (n, d) = arm.plane_b();
        assert!((n.dot(&arm.origin_b()) - d).abs() < 1e-15);
    }
    // equilateral platform of side 0.075 (as printed: 0.07500005)
    for s in g.sides_m() {
        assert!((s - 0.075).abs() < 1e-7, "{s}");
    }
}

#[test]
fn matches_reference_vectors() {
    // The reference is itself consistent to ~2e-10 rad only: at X0 its three
    // arms (identical by symmetry) differ by 2.2e-10 rad in θ and 1.6e-11 m
    // in the arm points. Largest deviations seen: θ 2.2e-10, lengths 1.7e-11.
    let m = Mepam::thesis();
    let (mut worst_theta, mut worst_len) = (0.0_f64, 0.0_f64);
    for case in reference_poses() {
        let x = floats(&case["X"]);
        let p = Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]);
        let ik = m.ik_full(&p).unwrap();
        let theta = floats(&case["theta"]);
        for (k, t) in theta.iter().enumerate() {
            worst_theta = worst_theta.max((ik.q[k] - t).abs());
        }
        let slides = floats(&case["slides"]);
        for i in 0..ARMS {
            worst_len = worst_len.max((ik.slides_m[i] - slides[i]).abs());
            let a = floats(&case["arm_points"][i]);
            worst_len = worst_len.max((ik.arm_points_m[i] - Vector2::new(a[0], a[1])).amax());
            let v = floats(&case["vertices_b"][i]);
            worst_len = worst_len.max((ik.vertices_b[i] - Vector3::new(v[0], v[1], v[2])).amax());
            assert!(ik.q[2 * i + 1] - ik.q[2 * i] > 0.0, "elbow branch");
        }
        // the joints put the arms at the arm points
        let back = m.arm_points(&ik.q).unwrap();
        for (b, a) in back.iter().zip(&ik.arm_points_m) {
            assert!((b - a).norm() < 1e-14);
        }
    }
    assert!(worst_theta < 1e-9, "θ off by {worst_theta:e}");
    assert!(worst_len < 1e-10, "lengths off by {worst_len:e}");
    println!("worst θ {worst_theta:e} rad, worst length {worst_len:e} m");
}

#[test]
fn home_pose_has_equal_slides_and_reach() {
    let m = Mepam::thesis();
    let ik = m.ik_full(&pose(&X0)).unwrap();
    for i in 0..ARMS {
        assert!((ik.slides_m[i] - 0.13438).abs() < 5e-6, "slide {}", ik.slides_m[i]);
        assert!((ik.slides_m[i] - ik.slides_m[0]).abs() < 1e-10);
        let reach = (ik.arm_points_m[i] - m.geometry.arms[i].sun_m).norm();
        assert!((reach - 0.0764).abs() < 5e-5, "reach {reach}");
    }
}

#[test]
fn thesis_targets_are_reachable_away_from_singularities() {
    let m = Mepam::thesis();
    for x in std::iter::once(X0).chain(TARGETS) {
        let p = pose(&x);
        let ik = m.ik_full(&p).unwrap();
        let s = m.singularities(&p, &ik.q);
        for (i, v) in s.serial.iter().enumerate() {
            assert!(v.abs() > 0.2, "arm {i} near serial singularity at {x:?}: {v}");
            let reach = (ik.arm_points_m[i] - m.geometry.arms[i].sun_m).norm();
            assert!(reach < 0.231, "reach {reach} at {x:?}");
        }
        assert!(s.parallel.abs() > 0.1, "parallel measure {} at {x:?}", s.parallel);
        m.check_slides(&ik.slides_m).unwrap();
        assert!(m.inverse_jacobian(&p).is_ok());
    }
}

#[test]
fn arm_ik_inverts_arm_fk_in_both_branches() {
    let mut m = Mepam::thesis();
    let mut rng = Lcg(7);
    for _ in 0..200 {
        let (ta, d) = (rng.uniform(-PI, PI), rng.uniform(0.05, PI - 0.05));
        for branch in [ElbowBranch::Positive, ElbowBranch::Negative] {
            m.elbows[1] = branch;
            let tb = ta + branch.sign() * d;
            let a = m.arm_point(1, ta, tb).unwrap();
            let (ia, ib) = m.arm_ik(1, &a).unwrap();
            assert!((wrap_angle(ia - ta)).abs() < 1e-9, "{branch:?} {ta} {tb}");
            assert!((wrap_angle(ib - tb)).abs() < 1e-9);
            assert!(((ib - ia) - branch.sign() * d).abs() < 1e-9);
        }
    }
}

#[test]
fn unreachable_and_bad_inputs_are_errors_not_nan() {
    let m = Mepam::thesis();
    assert!(matches!(m.arm_ik(2, &Vector2::new(0.0, 0.5)), Err(GeometryError::ArmOutOfReach { arm: 3, .. })));
    assert!(matches!(m.arm_ik(3, &Vector2::new(0.0, 0.2)), Err(GeometryError::Invalid { .. })));
    assert!(matches!(m.ik(&Pose::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0)), Err(GeometryError::ArmOutOfReach { .. })));
    let nan = Pose::new(f64::NAN, 0.0, 0.2, 0.0, 0.0, 0.0);
    assert!(matches!(m.ik(&nan), Err(GeometryError::NotFinite { .. })));
    assert!(matches!(m.inverse_jacobian(&nan), Err(GeometryError::NotFinite { .. })));
    let mut q = m.ik(&pose(&X0)).unwrap();
    q[3] = f64::INFINITY;
    assert!(m.arm_points(&q).is_err() && m.arm_link_segments_b(&q).is_err());
    let bad_line = Line { u: Vector3::new(f64::NAN, 0.0, 0.0), h: Vector3::zeros() };
    assert!(m.arm_point_from_line(0, &bad_line).is_err());
    assert!(matches!(m.check_slides(&Vector3::new(0.1, -0.01, 0.1)), Err(GeometryError::SlideOffRod { leg: 2, .. })));
    assert!(m.check_slides(&Vector3::new(0.1, f64::NAN, 0.1)).is_err());
}

#[test]
fn leg_line_meets_its_plane_at_the_arm_point() {
    let m = Mepam::thesis();
    let c_from_b =
        Isometry3::from_parts(Translation3::new(0.05, -0.1, 0.9), UnitQuaternion::from_euler_angles(2.8, 0.2, -0.4));
    for p in random_poses(11, 30) {
        let q = m.ik(&p).unwrap();
        let arm_points = m.arm_points(&q).unwrap();
        let lines = m.leg_lines_b(&arm_points);
        let of_pose = m.leg_lines_of_pose(&p);
        let vertices = m.vertices_b(&p);
        for i in 0..ARMS {
            assert!((lines[i].u - of_pose[i].u).norm() < 1e-15);
            assert!((lines[i].h - of_pose[i].h).norm() < 1e-12);
            assert!(lines[i].distance_to_point(&vertices[i]) < 1e-12);
            assert!(lines[i].u.dot(&lines[i].h).abs() < 1e-15);
        }
        // through the camera frame and back, either direction sign
        let seen: [Line; ARMS] = std::array::from_fn(|i| {
            let l = lines[i].transformed(&c_from_b).transformed(&c_from_b.inverse());
            if i == 1 {
                l.reversed()
            } else {
                l
            }
        });
        let back = m.arm_points_from_lines(&seen).unwrap();
        for i in 0..ARMS {
            assert!((back[i] - arm_points[i]).norm() < 1e-12, "arm {i}");
        }
    }
}

#[test]
fn line_parallel_to_its_plane_is_rejected() {
    let m = Mepam::thesis();
    let arm = &m.geometry.arms[1];
    let l = Line::from_point_direction(&arm.origin_b(), &arm.x_axis_b()).unwrap();
    assert!(matches!(m.arm_point_from_line(1, &l), Err(GeometryError::LineParallelToPlane { .. })));
    let tilted = arm.x_axis_b() + 1e-4 * arm.normal_b();
    let l = Line::from_point_direction(&arm.origin_b(), &tilted).unwrap();
    assert!(m.arm_point_from_line(1, &l).is_err());
}

#[test]
fn inverse_jacobian_matches_finite_differences_of_ik() {
    let m = Mepam::thesis();
    let eps = 1e-6;
    for p in random_poses(3, 40).into_iter().chain(TARGETS.iter().map(pose)) {
        let j = m.inverse_jacobian(&p).unwrap();
        let x = p.to_vector();
        for k in 0..6 {
            let dx = Vector6::from_fn(|r, _| if r == k { eps } else { 0.0 });
            let plus = m.ik(&Pose::from_vector(&(x + dx))).unwrap();
            let minus = m.ik(&Pose::from_vector(&(x - dx))).unwrap();
            let fd = (plus - minus) / (2.0 * eps);
            let col = j.column(k);
            assert!((fd - col).norm() < 1e-6 * (1.0 + col.norm()), "col {k} at {:?}: fd {fd} vs {col}", x);
        }
        // eq. 5.33: A ẋ + B q̇ = 0 with q̇ = J⁺ ẋ
        let q = m.ik(&p).unwrap();
        assert!((m.a_matrix(&p) + m.b_matrix(&q) * j).norm() < 1e-12);
    }
}

#[test]
fn leg_moment_jacobian_matches_finite_differences() {
    let m = Mepam::thesis();
    let eps = 1e-6;
    for p in random_poses(5, 20) {
        let jac = m.leg_moment_jacobian(&p);
        let x = p.to_vector();
        for k in 0..6 {
            let dx = Vector6::from_fn(|r, _| if r == k { eps } else { 0.0 });
            let lp = m.leg_lines_of_pose(&Pose::from_vector(&(x + dx)));
            let lm = m.leg_lines_of_pose(&Pose::from_vector(&(x - dx)));
            for i in 0..ARMS {
                let fd = (lp[i].h - lm[i].h) / (2.0 * eps);
                assert!((fd - jac[i].column(k)).norm() < 1e-8, "leg {i} col {k}");
                assert!((lp[i].u - lm[i].u).norm() < 1e-15);
            }
        }
    }
}

#[test]
fn serial_singularity_stops_the_inverse_jacobian() {
    let m = Mepam::thesis();
    let p = pose(&X0);
    let mut q = m.ik(&p).unwrap();
    q[3] = q[2]; // arm 2 stretched
    assert_eq!(Mepam::serial_singularity(&q)[1], 0.0);
    assert!(matches!(m.inverse_jacobian_at(&p, &q), Err(GeometryError::Singular { .. })));
}

#[test]
fn parallel_singularity_depends_on_orientation_only_and_vanishes_for_a_vertical_platform() {
    let m = Mepam::thesis();
    let home = m.parallel_singularity(&pose(&X0));
    assert!(home.abs() > 0.5, "{home}");
    let moved = m.parallel_singularity(&Pose::new(0.03, -0.02, 0.25, -FRAC_PI_4, 0.0, 0.0));
    assert!((moved - home).abs() < 1e-12);
    // thesis 5.4: the platform plane containing z is singular
    for rpy in [(0.3, 0.0, FRAC_PI_2), (-1.0, FRAC_PI_2, 0.0), (0.7, 0.2, FRAC_PI_2)] {
        let v = m.parallel_singularity(&Pose::new(0.0, 0.0, 0.2, rpy.0, rpy.1, rpy.2));
        assert!(v.abs() < 1e-12, "{rpy:?}: {v}");
    }
}

#[test]
fn segments_for_rendering_join_up() {
    let m = Mepam::thesis();
    let p = pose(&TARGETS[1]);
    let ik = m.ik_full(&p).unwrap();
    let links = m.arm_link_segments_b(&ik.q).unwrap();
    let rods = m.rod_segments_b(&ik.arm_points_m);
    for i in 0..ARMS {
        let arm = &m.geometry.arms[i];
        assert!((links[i][0].0 - arm.point_b(&arm.sun_m, 0.0)).norm() < 1e-15);
        assert!((links[i][0].1 - links[i][1].0).norm() < 1e-15);
        assert!(((links[i][0].1 - links[i][0].0).norm() - arm.link_a_m).abs() < 1e-12);
        assert!((links[i][1].1 - rods[i].0).norm() < 1e-12);
        let rod = rods[i].1 - rods[i].0;
        assert!((rod.norm() - m.geometry.rod_length_m).abs() < 1e-12);
        assert!((rod.normalize() - arm.normal_b()).norm() < 1e-12);
        // the vertex rides on the rod
        let t = (ik.vertices_b[i] - rods[i].0).dot(&arm.normal_b());
        assert!((t - ik.slides_m[i]).abs() < 1e-12 && t > 0.0 && t < rod.norm());
    }
}
