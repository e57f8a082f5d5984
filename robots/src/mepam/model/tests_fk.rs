//! Forward kinematics: all assembly modes, the Newton fast path, the
//! closest solution.

use nalgebra::{Vector2, Vector3, Vector6};

use super::tests::{floats, pose, random_poses, reference_poses, Lcg, TARGETS, X0};
use super::*;

/// Pose distance for the round trips: position (m) and angles (rad).
fn pose_error(a: &Pose, b: &Pose) -> f64 {
    (a.to_vector() - b.to_vector()).amax()
}

/// Every solution satisfies eq. 5.9 and puts `B_i` on leg line `i`.
fn assert_exact(m: &Mepam, arm_points: &ArmPoints, s: &FkSolution) {
    let lines = m.leg_lines_b(arm_points);
    let from_pose = m.vertices_b(&s.pose);
    for i in 0..ARMS {
        assert!(lines[i].distance_to_point(&s.vertices_b[i]) < 1e-12);
        assert!((from_pose[i] - s.vertices_b[i]).norm() < 1e-12, "pose ↔ vertices");
    }
    for e in m.side_errors_m(&s.vertices_b) {
        assert!(e.abs() < 1e-12, "side error {e}");
    }
    let (_, slides) = m.arm_points_of_pose(&s.pose);
    assert!((slides - s.slides_m).norm() < 1e-12);
}

#[test]
fn fk_all_contains_the_true_pose_and_only_exact_solutions() {
    let m = Mepam::thesis();
    let mut counts = [0usize; 9];
    let poses: Vec<Pose> =
        random_poses(1, 200).into_iter().chain(TARGETS.iter().map(pose)).chain(std::iter::once(pose(&X0))).collect();
    for p in &poses {
        let q = m.ik(p).unwrap();
        // through the leg lines, as the estimator will do
        let lines = m.leg_lines_b(&m.arm_points(&q).unwrap());
        let arm_points = m.arm_points_from_lines(&lines).unwrap();
        let all = m.fk_all(&arm_points).unwrap();
        assert!(!all.is_empty() && all.len() <= 8);
        counts[all.len()] += 1;
        for s in &all {
            assert_exact(&m, &arm_points, s);
        }
        let found = all.iter().filter(|s| pose_error(&s.pose, p) < 1e-10).count();
        assert_eq!(found, 1, "true pose {:?} among {} solutions", p.to_vector(), all.len());
        // distinct slide triples
        for (a, s) in all.iter().enumerate() {
            for t in &all[a + 1..] {
                assert!((s.slides_m - t.slides_m).amax() > 1e-6);
            }
        }
    }
    // the workspace has several assembly modes almost everywhere
    assert!(counts[1] + counts[0] < poses.len() / 2, "counts {counts:?}");
}

#[test]
fn elimination_polynomial_vanishes_at_every_solution() {
    let m = Mepam::thesis();
    for p in random_poses(17, 20) {
        let (arm_points, slides) = m.arm_points_of_pose(&p);
        assert!(m.elimination_residual(&arm_points, slides[0]).unwrap().abs() < 1e-12);
        for s in m.fk_all(&arm_points).unwrap() {
            let r = m.elimination_residual(&arm_points, s.slides_m[0]).unwrap();
            assert!(r.abs() < 1e-11, "{r}");
        }
    }
}

#[test]
fn no_newton_start_finds_a_solution_that_fk_all_missed() {
    // completeness, checked by brute force: Newton from a grid of slide
    // triples only ever lands on solutions that fk_all reported.
    let m = Mepam::thesis();
    let mut rng = Lcg(99);
    for p in random_poses(23, 12) {
        let (arm_points, _) = m.arm_points_of_pose(&p);
        let all = m.fk_all(&arm_points).unwrap();
        for _ in 0..150 {
            let s = Vector3::new(rng.uniform(-0.6, 0.8), rng.uniform(-0.6, 0.8), rng.uniform(-0.6, 0.8));
            let Ok(sol) = newton_from_slides(&m, &arm_points, &s) else {
                continue;
            };
            assert!(
                all.iter().any(|t| (t.slides_m - sol.slides_m).amax() < 1e-8),
                "Newton found {:?}, fk_all has {:?}",
                sol.slides_m,
                all.iter().map(|t| t.slides_m).collect::<Vec<_>>()
            );
        }
    }
}

/// fk_newton from (about) a slide triple: the points at those slides are not
/// congruent to the platform in general, so start from the pose of eqs.
/// 5.14–5.16 of those points (Newton only uses its slides).
fn newton_from_slides(m: &Mepam, arm_points: &ArmPoints, slides: &Vector3<f64>) -> Result<FkSolution, GeometryError> {
    let v: [Vector3<f64>; ARMS] = std::array::from_fn(|i| m.geometry.arms[i].point_b(&arm_points[i], slides[i]));
    let start = m.pose_from_vertices(&v, None)?;
    m.fk_newton(arm_points, &start)
}

#[test]
fn fk_newton_returns_the_pose_from_a_nearby_guess() {
    let m = Mepam::thesis();
    let mut rng = Lcg(5);
    for p in random_poses(2, 300) {
        let q = m.ik(&p).unwrap();
        let arm_points = m.arm_points(&q).unwrap();
        let d = Vector6::from_fn(|k, _| rng.uniform(-1.0, 1.0) * if k < 3 { 0.005 } else { 0.03 });
        let guess = Pose::from_vector(&(p.to_vector() + d));
        let s = m.fk_newton(&arm_points, &guess).unwrap();
        assert!(pose_error(&s.pose, &p) < 1e-10, "{:?}", p.to_vector());
        assert_exact(&m, &arm_points, &s);
    }
}

#[test]
fn fk_closest_keeps_the_assembly_mode_from_a_perturbed_guess() {
    // A guess keeps its mode when it is nearer to it than to the others: the
    // perturbation is scaled to a quarter of the distance (largest vertex
    // displacement) to the nearest other mode.
    let m = Mepam::thesis();
    let mut rng = Lcg(8);
    let displacement = |a: &Pose, b: &Pose| {
        let (va, vb) = (m.vertices_b(a), m.vertices_b(b));
        (0..ARMS).map(|i| (va[i] - vb[i]).norm()).fold(0.0, f64::max)
    };
    for p in random_poses(4, 200) {
        let arm_points = m.arm_points(&m.ik(&p).unwrap()).unwrap();
        let separation = m
            .fk_all(&arm_points)
            .unwrap()
            .iter()
            .map(|s| displacement(&s.pose, &p))
            .filter(|d| *d > 1e-9)
            .fold(f64::INFINITY, f64::min);
        let d = Vector6::from_fn(|k, _| rng.uniform(-1.0, 1.0) * if k < 3 { 0.01 } else { 0.05 });
        let mut guess = Pose::from_vector(&(p.to_vector() + d));
        let moved = displacement(&guess, &p);
        if moved > 0.25 * separation {
            guess = Pose::from_vector(&(p.to_vector() + d * (0.25 * separation / moved)));
        }
        // angles of the guess on another 2π branch: the result follows it
        guess.rpy_rad.x += std::f64::consts::TAU;
        let s = m.fk_closest(&arm_points, &guess).unwrap();
        let mut expected = p;
        expected.rpy_rad.x += std::f64::consts::TAU;
        assert!(pose_error(&s.pose, &expected) < 1e-10, "{:?} got {:?}", p.to_vector(), s.pose.to_vector());
        assert!(s.normal_up());
    }
}

#[test]
fn fk_recovers_the_reference_poses() {
    let m = Mepam::thesis();
    for case in reference_poses() {
        let x = floats(&case["X"]);
        let p = Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]);
        let arm_points: ArmPoints = std::array::from_fn(|i| {
            let a = floats(&case["arm_points"][i]);
            Vector2::new(a[0], a[1])
        });
        let s = m.fk_closest(&arm_points, &pose(&X0)).unwrap();
        assert!(pose_error(&s.pose, &p) < 1e-9, "{:?}", s.pose.to_vector());
        let slides = floats(&case["slides"]);
        for (got, want) in s.slides_m.iter().zip(&slides) {
            assert!((got - want).abs() < 1e-9);
        }
    }
}

#[test]
fn fk_all_works_with_a_miscalibrated_arm() {
    // planes no longer at exactly 120°: the elimination polynomial has its
    // full degree 8, two roots far away.
    let mut m = Mepam::thesis();
    m.geometry.arms[1].azimuth_rad += 0.02;
    m.geometry.arms[2].plane_radius_m += 0.003;
    m.geometry.vertices_e_m[0].x += 0.001;
    for p in random_poses(6, 40) {
        let Ok(q) = m.ik(&p) else { continue };
        let arm_points = m.arm_points(&q).unwrap();
        let all = m.fk_all(&arm_points).unwrap();
        for s in &all {
            assert_exact(&m, &arm_points, s);
        }
        assert_eq!(all.iter().filter(|s| pose_error(&s.pose, &p) < 1e-10).count(), 1);
    }
}

#[test]
fn unassemblable_and_bad_arm_points_are_errors() {
    let m = Mepam::thesis();
    // arm points far apart vertically: no triangle of side 0.075 fits
    let far = [Vector2::new(0.0, 0.0), Vector2::new(0.0, 0.5), Vector2::new(0.0, 1.0)];
    assert!(m.fk_all(&far).unwrap().is_empty());
    assert!(matches!(m.fk_closest(&far, &pose(&X0)), Err(GeometryError::NoAssemblyMode { .. })));
    assert!(matches!(m.fk_newton(&far, &pose(&X0)), Err(GeometryError::NewtonDiverged { .. })));
    let mut nan = m.arm_points_of_pose(&pose(&X0)).0;
    nan[1].x = f64::NAN;
    assert!(matches!(m.fk_all(&nan), Err(GeometryError::NotFinite { .. })));
    assert!(m.fk_newton(&nan, &pose(&X0)).is_err());
    let ok = m.arm_points_of_pose(&pose(&X0)).0;
    let bad_guess = Pose::new(0.0, f64::NAN, 0.2, 0.0, 0.0, 0.0);
    assert!(m.fk_newton(&ok, &bad_guess).is_err());
    assert!(m.fk_closest(&ok, &bad_guess).is_err());
}

/// Independent solver that uses the structure of MEPaM: the legs are
/// horizontal, so every solution keeps the vertex heights `h_i = A_iz`; the
/// horizontal projection of the platform is the triangle of sides
/// `sqrt(d_ij² − (h_i − h_j)²)` or its mirror image, placed by a rotation
/// `ψ` about `z` and a translation `t` with `x_iᵀ(Rψ p_i + t) = A_ix`. With
/// `w` the left null vector of `N = [x_iᵀ]` this is
/// `a cos ψ + b sin ψ = c`: at most 2 solutions per mirror image, 4 in all.
fn closed_form_slides(m: &Mepam, arm_points: &ArmPoints) -> Vec<Vector3<f64>> {
    let g = &m.geometry;
    let h: [f64; ARMS] = std::array::from_fn(|i| arm_points[i].y);
    let d = g.sides_m();
    let s2 =
        [d[0] * d[0] - (h[0] - h[1]).powi(2), d[1] * d[1] - (h[1] - h[2]).powi(2), d[2] * d[2] - (h[2] - h[0]).powi(2)];
    if s2.iter().any(|v| *v < 0.0) {
        return Vec::new();
    }
    let s01 = s2[0].sqrt();
    let px = (s2[0] + s2[2] - s2[1]) / (2.0 * s01);
    let py2 = s2[2] - px * px;
    if py2 < 0.0 {
        return Vec::new();
    }
    let xs: [Vector2<f64>; ARMS] = std::array::from_fn(|i| g.arms[i].x_axis_b().xy());
    let n = nalgebra::Matrix3x2::from_rows(&[xs[0].transpose(), xs[1].transpose(), xs[2].transpose()]);
    let w = n.column(0).cross(&n.column(1));
    let c_rhs: [f64; ARMS] = std::array::from_fn(|i| arm_points[i].x + g.arms[i].x_axis_b().dot(&g.arms[i].origin_b()));
    let mut out = Vec::new();
    for mirror in [1.0, -1.0] {
        let p = [Vector2::zeros(), Vector2::new(s01, 0.0), Vector2::new(px, mirror * py2.sqrt())];
        let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
        for i in 0..ARMS {
            a += w[i] * xs[i].dot(&p[i]);
            b += w[i] * xs[i].dot(&Vector2::new(-p[i].y, p[i].x));
            c += w[i] * c_rhs[i];
        }
        let rho = a.hypot(b);
        if c.abs() > rho {
            continue;
        }
        for sign in [1.0, -1.0] {
            let psi = b.atan2(a) + sign * (c / rho).acos();
            let rot = nalgebra::Rotation2::new(psi);
            let rhs = Vector3::from_fn(|i, _| c_rhs[i] - xs[i].dot(&(rot * p[i])));
            let Some(t) = (n.transpose() * n).try_inverse().map(|inv| inv * n.transpose() * rhs) else {
                continue;
            };
            out.push(Vector3::from_fn(|i, _| {
                let bh = rot * p[i] + t;
                g.arms[i].to_plane(&Vector3::new(bh.x, bh.y, h[i])).y
            }));
        }
    }
    out
}

#[test]
fn fk_all_agrees_with_the_closed_form_of_horizontal_legs() {
    // completeness against an independent solver; also the structure of the
    // solution set: exactly two modes with the platform normal up (the
    // true one and its partner turned about z, same z, φ2, φ3), and 0 or 2
    // upside-down modes.
    let mut calibrated = Mepam::thesis();
    calibrated.geometry.arms[1].azimuth_rad += 0.02;
    calibrated.geometry.vertices_e_m[0].x += 0.001;
    let mut with_down = 0;
    for m in [Mepam::thesis(), calibrated] {
        for p in random_poses(31, 300) {
            let (arm_points, _) = m.arm_points_of_pose(&p);
            let all = m.fk_all(&arm_points).unwrap();
            let closed = closed_form_slides(&m, &arm_points);
            assert_eq!(all.len(), closed.len(), "at {:?}", p.to_vector());
            for l in &closed {
                assert!(all.iter().any(|s| (s.slides_m - l).amax() < 1e-9));
            }
            let up: Vec<_> = all.iter().filter(|s| s.normal_up()).collect();
            assert_eq!(up.len(), 2);
            for s in &up {
                assert!((s.pose.position_m.z - p.position_m.z).abs() < 1e-12);
                // the partner differs by a turn about the vertical only
                let turn = s.pose.rotation() * p.rotation().transpose();
                assert!((turn * Vector3::z() - Vector3::z()).norm() < 1e-9);
            }
            if all.len() == 4 {
                with_down += 1;
            }
        }
    }
    assert!(with_down > 0, "some poses have upside-down modes too");
}

#[test]
fn elimination_polynomial_has_degree_four_because_the_legs_are_horizontal() {
    // Bézout allows 8; with every y_i ⊥ z the coefficients of l_1^5..l_1^8
    // cancel identically (the thesis's eq. 5.13 is of order four).
    let mut calibrated = Mepam::thesis();
    calibrated.geometry.arms[1].azimuth_rad += 0.02;
    calibrated.geometry.arms[2].plane_radius_m += 0.003;
    calibrated.geometry.vertices_e_m[0].x += 0.001;
    for m in [Mepam::thesis(), calibrated] {
        for p in random_poses(41, 50) {
            let c = m.elimination_coefficients(&m.arm_points_of_pose(&p).0).unwrap();
            let max = c.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            assert!(c[4].abs() > 1e-6 * max, "{c:?}");
            assert!(c[5..].iter().all(|v| v.abs() < 1e-12 * max), "{c:?}");
        }
    }
}
