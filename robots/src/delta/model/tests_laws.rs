//! The two laws' matrices, checked by finite differences.

use nalgebra::{Isometry3, Matrix3, SMatrix, Translation3, UnitQuaternion, Vector3};

use super::laws::*;
use super::tests::box_grid;
use super::*;
use kinematics::Line;

/// A camera pose `c_from_b` off every axis (the algebra holds for any).
fn camera() -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.12, -0.31, 1.4), UnitQuaternion::from_euler_angles(2.1, -0.4, 0.7))
}

/// Forearm lines at `p` (elbows out) in the frame `c_from_b`.
fn lines_at(m: &Delta, p_b: &Vector3<f64>, c_from_b: &Isometry3<f64>) -> [Line; ARMS] {
    m.forearm_lines_c(p_b, &m.ik(p_b).unwrap(), c_from_b).unwrap()
}

#[test]
fn direction_law_matrix_predicts_the_error_rate_in_both_frames() {
    let m = Delta::default_delta();
    let pose = camera();
    let r_cb = pose.rotation;
    let target = Vector3::new(0.1, -0.15, -0.75);
    for p in box_grid(3) {
        let theta = m.ik(&p).unwrap();
        // base frame: ė = Nᵀ ṗ with u_d fixed (the target's directions)
        let u_d = m.forearm_directions_b(&target, &m.ik(&target).unwrap()).unwrap();
        let n_t = direction_law_matrix(&m.direction_interaction_b(&p, &theta).unwrap(), &u_d);
        let e_of = |q: &Vector3<f64>| direction_error(&m.forearm_directions_b(q, &m.ik(q).unwrap()).unwrap(), &u_d);
        check_9x3(&e_of, &p, &n_t, "base");
        // camera frame: features u_c, matrices R M Rᵀ, velocity ṗ_c = R ṗ
        let u_dc = u_d.map(|u| r_cb * u);
        let n_c = direction_law_matrix(&m.direction_interaction_c(&p, &theta, &r_cb).unwrap(), &u_dc);
        let e_c = |q_c: &Vector3<f64>| {
            let q = pose.inverse_transform_point(&(*q_c).into()).coords;
            let s = direction_features(&lines_at(&m, &q, &pose));
            let u = std::array::from_fn(|i| Vector3::new(s[3 * i], s[3 * i + 1], s[3 * i + 2]));
            direction_error(&u, &u_dc)
        };
        check_9x3(&e_c, &pose.transform_point(&p.into()).coords, &n_c, "camera");
        // the hidden-robot measure does not depend on the frame
        let own = m.forearm_directions_b(&p, &theta).unwrap().map(|u| r_cb * u);
        let in_c = HiddenRobotMeasure::of(
            &direction_law_matrix(&m.direction_interaction_c(&p, &theta, &r_cb).unwrap(), &own),
            m.geometry.forearm_m,
        );
        let in_b = m.hidden_robot_measure(&p, &theta).unwrap();
        assert!((in_c.sigma_min_per_m - in_b.sigma_min_per_m).abs() < 1e-12);
        assert!((in_c.sigma_max_per_m - in_b.sigma_max_per_m).abs() < 1e-12);
    }
}

/// Central differences of a 9-vector function against a 9×3 matrix.
fn check_9x3(f: &dyn Fn(&Vector3<f64>) -> SMatrix<f64, 9, 1>, x: &Vector3<f64>, a: &SMatrix<f64, 9, 3>, what: &str) {
    let h = 1e-6;
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = h;
        let fd = (f(&(x + e)) - f(&(x - e))) / (2.0 * h);
        assert!((fd - a.column(k)).amax() < 1e-6 * a.amax(), "{what} column {k} at {x}: {fd} vs {}", a.column(k));
    }
}

#[test]
fn direction_error_vanishes_at_the_desired_directions() {
    let m = Delta::default_delta();
    let p = start_position_m();
    let u = m.forearm_directions_b(&p, &m.ik(&p).unwrap()).unwrap();
    assert!(direction_error(&u, &u).amax() < 1e-16);
    let s = direction_features(&lines_at(&m, &p, &Isometry3::identity()));
    for (i, ui) in u.iter().enumerate() {
        assert!((s.fixed_rows::<3>(3 * i) - ui).amax() < 1e-15);
    }
}

#[test]
fn hidden_robot_is_singular_with_all_upper_arms_horizontal() {
    // θ = 0 on every arm: ∂B_i/∂θ_i = (0, 0, −l_a) for all i, so ṗ = ż
    // leaves every forearm direction unchanged. The point, on the z axis:
    let m = Delta::default_delta();
    let g = &m.geometry;
    let reach = g.base_radius_m + g.upper_arm_m - g.platform_radius_m;
    let p = Vector3::new(0.0, 0.0, -(g.forearm_m * g.forearm_m - reach * reach).sqrt());
    let theta = m.ik(&p).unwrap();
    assert!(theta.amax() < 1e-15, "{theta}");
    let h = m.hidden_robot_measure(&p, &theta).unwrap();
    assert!(h.normalised < 1e-12, "{h:?}");
    let (lo, hi) = working_box_m();
    assert!(p.z > lo.z && p.z < hi.z, "inside the working box");
    let m_dir = m.direction_interaction_b(&p, &theta).unwrap();
    for mi in &m_dir {
        assert!((mi * Vector3::z()).norm() < 1e-14, "ż does not move u_i");
    }
    // the real robot is regular there
    let s = m.singularities(&p, &theta).unwrap();
    assert!(s.type2.abs() > 0.1 && s.type1_min_normalised(g.upper_arm_m) > 0.5, "{s:?}");
    // and the law is regular at the start point
    let p0 = start_position_m();
    assert!(m.hidden_robot_measure(&p0, &m.ik(&p0).unwrap()).unwrap().normalised > 0.05);
}

#[test]
fn shifting_a_line_moves_its_points() {
    let a = Vector3::new(0.3, -0.2, 0.5);
    let line = Line::from_point_direction(&a, &Vector3::new(0.2, 0.9, -0.4)).unwrap();
    let s = Vector3::new(-0.05, 0.11, 0.02);
    let moved = shifted_line(&line, &s);
    assert!(moved.distance_to_point(&(a + s)) < 1e-16);
    assert!(moved.h.dot(&moved.u).abs() < 1e-16);
}

#[test]
fn platform_point_of_the_lines_at_p_is_p() {
    let m = Delta::default_delta();
    let pose = camera();
    let offsets_c = m.platform_offsets_c(&pose.rotation);
    let offsets_b = m.geometry.platform_offsets_b();
    for p in box_grid(5) {
        let l_b = line_features(&lines_at(&m, &p, &Isometry3::identity()));
        assert!((platform_point_from_lines(&l_b, &offsets_b).unwrap() - p).norm() < 1e-13);
        let l_c = line_features(&lines_at(&m, &p, &pose));
        let p_c = pose.transform_point(&p.into()).coords;
        assert!((platform_point_from_lines(&l_c, &offsets_c).unwrap() - p_c).norm() < 1e-13);
        let (x, _) = platform_point_jacobian(&l_c, &offsets_c).unwrap();
        assert!((x - p_c).norm() < 1e-13);
        assert_eq!(lines_from_features(&l_c), lines_at(&m, &p, &pose));
    }
}

#[test]
fn platform_point_jacobian_matches_finite_differences() {
    let m = Delta::default_delta();
    let pose = camera();
    let offsets = m.platform_offsets_c(&pose.rotation);
    for p in box_grid(3) {
        let l = line_features(&lines_at(&m, &p, &pose));
        let (_, dg) = platform_point_jacobian(&l, &offsets).unwrap();
        let h = 1e-6;
        for k in 0..18 {
            let (mut plus, mut minus) = (l, l);
            plus[k] += h;
            minus[k] -= h;
            let fd = (platform_point_from_lines(&plus, &offsets).unwrap()
                - platform_point_from_lines(&minus, &offsets).unwrap())
                / (2.0 * h);
            assert!((fd - dg.column(k)).amax() < 1e-6 * dg.amax(), "feature {k} at {p}: {fd} vs {}", dg.column(k));
        }
    }
}

#[test]
fn line_interaction_matches_finite_differences_and_inverts_g() {
    let m = Delta::default_delta();
    for pose in [Isometry3::identity(), camera()] {
        let offsets = m.platform_offsets_c(&pose.rotation);
        for p in box_grid(3) {
            let theta = m.ik(&p).unwrap();
            let l_mat = m.line_interaction_c(&p, &theta, &pose).unwrap();
            let l_of = |q_c: &Vector3<f64>| {
                line_features(&lines_at(&m, &pose.inverse_transform_point(&(*q_c).into()).coords, &pose))
            };
            let p_c = pose.transform_point(&p.into()).coords;
            let h = 1e-6;
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                let fd = (l_of(&(p_c + e)) - l_of(&(p_c - e))) / (2.0 * h);
                assert!((fd - l_mat.column(k)).amax() < 1e-6 * l_mat.amax(), "column {k} at {p}");
            }
            // g ∘ l = id, so ∂g/∂l L = I; M_lᵀ = (∂g/∂l)⁺ is another right inverse
            let law = line_law_matrices(&l_of(&p_c), &offsets).unwrap();
            assert!((law.p * l_mat + Matrix3::identity()).amax() < 1e-10);
            assert!((law.p * law.m_t + Matrix3::identity()).amax() < 1e-10);
            assert!((law.point - p_c).norm() < 1e-13);
            // Moore–Penrose: M_lᵀ P is symmetric
            let mp = law.m_t * law.p;
            assert!((mp - mp.transpose()).amax() < 1e-10);
        }
    }
    let p0 = start_position_m();
    let base = m.line_interaction_b(&p0, &m.ik(&p0).unwrap()).unwrap();
    assert_eq!(base, m.line_interaction_c(&p0, &m.ik(&p0).unwrap(), &Isometry3::identity()).unwrap());
}

#[test]
fn bad_features_are_errors() {
    // three parallel lines have no least-squares point
    let line = Line::from_point_direction(&Vector3::zeros(), &Vector3::z()).unwrap();
    let parallel = line_features(&[line, shifted_line(&line, &Vector3::x()), shifted_line(&line, &Vector3::y())]);
    let offsets = DeltaGeometry::default_delta().platform_offsets_b();
    assert!(matches!(platform_point_from_lines(&parallel, &offsets), Err(DeltaError::Geometry(_))));
    assert!(line_law_matrices(&parallel, &offsets).is_err());
    let mut nan = LinePointJacobian::zeros();
    assert!(matches!(pinv_3x18(&nan), Err(DeltaError::PseudoInverse(_))));
    nan[(1, 4)] = f64::NAN;
    assert!(matches!(pinv_3x18(&nan), Err(DeltaError::PseudoInverse(_))));
}
