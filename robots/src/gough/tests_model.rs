//! The model against reference vectors computed outside the project
//! (testdata/gough-vectors.json: numpy/scipy), round trips and finite
//! differences.

use super::*;

/// testdata/gough-vectors.json.
fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("../../../testdata/gough-vectors.json")).expect("gough vectors parse")
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn rows(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(numbers).collect()
}

/// The scenario's geometry, home at `(0, 0, 0.45)`.
pub(crate) fn robot() -> Gough {
    let geometry = GoughGeometry::on_circles(
        (0.25, [-12.0, 12.0, 108.0, 132.0, 228.0, 252.0]),
        (0.15, [-48.0, 48.0, 72.0, 168.0, 192.0, 288.0]),
        [0.38, 0.62],
        0.012,
    );
    Gough { geometry, home: Pose::from_array([0.0, 0.0, 0.45, 0.0, 0.0, 0.0]) }
}

/// Pseudo-random poses in the working box (|x|, |y| ≤ 0.06 m, z in
/// [0.40, 0.56] m, each rotation-vector component in [−0.25, 0.25] rad / √3).
pub(crate) fn box_poses(n: usize, seed: u64) -> Vec<Pose> {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let r = 0.25 / 3f64.sqrt();
    (0..n)
        .map(|_| {
            let mut x = [0.0; 6];
            x[0] = -0.06 + 0.12 * next();
            x[1] = -0.06 + 0.12 * next();
            x[2] = 0.40 + 0.16 * next();
            for v in &mut x[3..] {
                *v = -r + 2.0 * r * next();
            }
            Pose::from_array(x)
        })
        .collect()
}

#[test]
fn the_joints_and_home_are_the_reference_s() {
    let (d, g) = (reference(), robot().geometry);
    for (i, a) in rows(&d["base_joints_m"]).iter().enumerate() {
        assert!((g.base_m[i] - Vector3::from_column_slice(a)).norm() < 1e-15, "A_{i}");
    }
    for (i, b) in rows(&d["platform_joints_platform_m"]).iter().enumerate() {
        assert!((g.platform_m[i] - Vector3::from_column_slice(b)).norm() < 1e-15, "b_{i}");
    }
    assert_eq!(numbers(&d["stroke_m"]), g.stroke_m.to_vec());
    let home = robot().ik(&robot().home).unwrap().lengths_m;
    for (l, r) in home.iter().zip(numbers(&d["home"]["leg_lengths_m"])) {
        assert!((l - r).abs() < 1e-15, "{l} {r}");
    }
}

#[test]
fn ik_and_the_inverse_jacobian_match_the_reference_at_ten_poses() {
    let d = reference();
    let cases = d["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 10);
    let m = robot();
    for c in cases {
        let x: [f64; 6] = numbers(&c["pose_xyz_rotvec"]).try_into().unwrap();
        let pose = Pose::from_array(x);
        let legs = m.ik(&pose).unwrap();
        let j = m.inverse_jacobian(&pose, &Vector3::zeros()).unwrap();
        for i in 0..LEGS {
            assert!((legs.lengths_m[i] - numbers(&c["leg_lengths_m"])[i]).abs() < 1e-14);
            let u = Vector3::from_column_slice(&rows(&c["leg_directions"])[i]);
            assert!((legs.u[i] - u).norm() < 1e-14);
            let b = Vector3::from_column_slice(&rows(&c["platform_joints_base_m"])[i]);
            assert!((legs.platform_b[i] - b).norm() < 1e-15);
            let row = &rows(&c["inverse_jacobian_at_base_origin"])[i];
            for k in 0..6 {
                assert!((j[(i, k)] - row[k]).abs() < 1e-14, "J_inv[{i}][{k}] {} {}", j[(i, k)], row[k]);
            }
        }
        // the pose's six numbers read back, and the rotation is scipy's
        let r = nalgebra::Rotation3::new(Vector3::new(x[3], x[4], x[5]));
        assert!((pose.r.to_rotation_matrix().matrix() - r.matrix()).amax() < 1e-15);
        assert!(Pose::from_array(pose.to_array()).to_array().iter().zip(x).all(|(a, b)| (a - b).abs() < 1e-15));
    }
}

#[test]
fn the_rotation_vector_reads_back_down_to_round_off() {
    for w in [Vector3::new(1e-12, -3e-13, 2e-12), Vector3::new(0.1, -0.2, 0.05), Vector3::new(0.0, 3.0, 0.0)] {
        let back = rotation_vector(&UnitQuaternion::new(w));
        assert!((back - w).norm() <= 1e-15 * w.norm().max(1.0) * 4.0, "{w} → {back}");
    }
    assert_eq!(rotation_vector(&UnitQuaternion::identity()), Vector3::zeros());
}

#[test]
fn fk_gives_back_random_poses_in_the_box_from_home() {
    let m = robot();
    for pose in box_poses(200, 7) {
        let q = m.joints_in_stroke(&pose).unwrap();
        let back = m.fk(&q).unwrap();
        assert!((back.p - pose.p).norm() < 1e-12, "{pose:?} → {back:?}");
        assert!(back.orientation_error_rad(&pose) < 1e-12, "{}", back.orientation_error_rad(&pose));
    }
    // a length no pose has is refused, not guessed
    let e = m.fk(&Vector6::new(0.3, 0.9, 0.3, 0.9, 0.3, 0.9)).unwrap_err();
    assert!(e.to_string().contains("residual"), "{e}");
    assert!(m.fk(&Vector6::repeat(f64::NAN)).is_err());
}

#[test]
fn the_inverse_jacobian_is_the_derivative_of_the_leg_lengths() {
    let m = robot();
    let o = Vector3::new(0.0, 0.0, -0.2);
    for pose in box_poses(20, 3) {
        let j = m.inverse_jacobian(&pose, &o).unwrap();
        for k in 0..6 {
            // a twist of the point o: the platform centre moves by v + ω × (p − o)
            let h = 1e-6;
            let mut tw = Vector6::zeros();
            tw[k] = 1.0;
            let (v, w) = (tw.fixed_rows::<3>(0).into_owned(), tw.fixed_rows::<3>(3).into_owned());
            let d = |s: f64| {
                let dp = (v + w.cross(&(pose.p - o))) * s;
                Pose { p: pose.p + dp, r: UnitQuaternion::new(w * s) * pose.r }
            };
            let fd = (m.ik(&d(h)).unwrap().lengths_m - m.ik(&d(-h)).unwrap().lengths_m) / (2.0 * h);
            assert!((fd - j.column(k)).amax() < 1e-9, "column {k}: {fd} vs {}", j.column(k));
        }
    }
}

#[test]
fn a_leg_out_of_its_stroke_is_named_with_its_length() {
    let m = robot();
    let high = Pose::from_array([0.0, 0.0, 0.75, 0.0, 0.0, 0.0]);
    let e = m.joints_in_stroke(&high).unwrap_err().to_string();
    assert!(e.contains("leg 1's length") && e.contains("0.76"), "{e}");
    let mut q = m.ik(&m.home).unwrap().lengths_m;
    q[3] = 0.379;
    assert_eq!(m.out_of_stroke(&q), Some((3, 0.379)));
    assert!(m.check_stroke(&q).unwrap_err().to_string().contains("leg 4's"));
}

#[test]
fn the_type2_measure_is_zero_where_j_inv_loses_rank() {
    let m = robot();
    let home = m.type2(&m.home).unwrap();
    assert!(home > 0.05, "{home}");
    for pose in box_poses(50, 11) {
        assert!(m.type2(&pose).unwrap() > 0.01);
    }
    // turned by 90° about z the platform joints' pairs line up with the legs
    // of the base's other pairs: the classic singular rotation of this design
    let measures: Vec<f64> = (0..=90)
        .map(|deg| {
            let pose = Pose::from_array([0.0, 0.0, 0.45, 0.0, 0.0, (deg as f64).to_radians()]);
            m.type2(&pose).unwrap()
        })
        .collect();
    let smallest = measures.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(smallest < 1e-3 * home, "{smallest} vs {home}");
}
