//! Geometry, inverse and forward kinematics, Jacobians, singularities.

use nalgebra::{Matrix3, Vector3};

use super::*;

/// testdata/delta-vectors.json: values computed independently of this code.
pub(super) fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("../../../../testdata/delta-vectors.json")).expect("delta vectors parse")
}

pub(super) fn vec3(v: &serde_json::Value) -> Vector3<f64> {
    let a: Vec<f64> = v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect();
    assert_eq!(a.len(), 3, "{v}");
    Vector3::new(a[0], a[1], a[2])
}

/// A 3×3 matrix from a list of three rows.
fn mat3(v: &serde_json::Value) -> Matrix3<f64> {
    let rows: Vec<Vector3<f64>> = v.as_array().expect("rows").iter().map(vec3).collect();
    assert_eq!(rows.len(), 3);
    Matrix3::from_rows(&[rows[0].transpose(), rows[1].transpose(), rows[2].transpose()])
}

/// A regular grid over the working box, `n` points per axis.
pub(super) fn box_grid(n: usize) -> impl Iterator<Item = Vector3<f64>> {
    let (lo, hi) = working_box_m();
    let at = move |k: usize, i: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / (n - 1) as f64;
    (0..n * n * n).map(move |k| Vector3::new(at(0, k % n), at(1, (k / n) % n), at(2, k / (n * n))))
}

/// Central difference of `f` at `x` along each axis (step `h`): column `k`
/// is `(f(x + h e_k) − f(x − h e_k)) / 2h`.
pub(super) fn central_difference(f: impl Fn(&Vector3<f64>) -> Vector3<f64>, x: &Vector3<f64>, h: f64) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = h;
        m.set_column(k, &((f(&(x + e)) - f(&(x - e))) / (2.0 * h)));
    }
    m
}

#[test]
fn reference_geometry_is_the_default_one() {
    let r = reference();
    let g = &r["geometry"];
    let d = DeltaGeometry::default_delta();
    let num = |k: &str| g[k].as_f64().expect(k);
    assert_eq!(num("base_radius_m"), d.base_radius_m);
    assert_eq!(num("platform_radius_m"), d.platform_radius_m);
    assert_eq!(num("upper_arm_m"), d.upper_arm_m);
    assert_eq!(num("forearm_m"), d.forearm_m);
    assert_eq!(num("forearm_radius_m"), d.forearm_radius_m);
    let deg = vec3(&g["arm_angles_deg"]);
    for i in 0..ARMS {
        assert!((deg[i].to_radians() - d.arm_angles_rad[i]).abs() < 1e-15);
    }
    d.validate().unwrap();
}

#[test]
fn matches_reference_vectors() {
    // The note states the conventions the vectors use; they are ours.
    let r = reference();
    let note = r["note"].as_str().unwrap();
    for word in ["elbow-out", "below", "j_plus maps p_dot to theta_dot", "m_dir[i] maps p_dot to u_i_dot (base frame)"]
    {
        assert!(note.contains(word), "note changed: {note}");
    }
    let m = Delta::default_delta();
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    let known = ["p_m", "theta_rad", "elbows_m", "attach_m", "forearm_u", "j_plus", "m_dir"];
    let mut worst = [0.0_f64; 7];
    for case in cases {
        let keys: Vec<&String> = case.as_object().unwrap().keys().collect();
        assert!(keys.iter().all(|k| known.contains(&k.as_str())) && keys.len() == known.len(), "{keys:?}");
        let p = vec3(&case["p_m"]);
        let ik = m.ik_full(&p).unwrap();
        let mut track = |k: usize, v: f64| worst[k] = worst[k].max(v);
        track(0, (ik.theta - vec3(&case["theta_rad"])).amax());
        let j_plus = m.inverse_jacobian(&p).unwrap();
        track(5, (j_plus - mat3(&case["j_plus"])).amax() / j_plus.amax());
        let m_dir = m.direction_interaction_b(&p, &ik.theta).unwrap();
        let u = m.forearm_directions_b(&p, &ik.theta).unwrap();
        for i in 0..ARMS {
            track(1, (ik.elbows_b[i] - vec3(&case["elbows_m"][i])).amax());
            track(2, (ik.attachments_b[i] - vec3(&case["attach_m"][i])).amax());
            track(3, (ik.forearm_u_b[i] - vec3(&case["forearm_u"][i])).amax());
            track(4, (u[i] - vec3(&case["forearm_u"][i])).amax());
            track(6, (m_dir[i] - mat3(&case["m_dir"][i])).amax());
        }
        // the reference is a configuration of the robot, in the default modes
        assert!(m.closure_errors_m(&p, &ik.theta).unwrap().iter().all(|e| e.abs() < 1e-14));
        assert_eq!(m.assembly_mode_of(&p, &ik.theta).unwrap(), AssemblyMode::Below);
    }
    println!("worst deviations (θ, B, C, u, u normalised, J⁺ relative, M): {worst:?}");
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < 1e-12, "field {} off by {w:e}", known[k.min(6)]);
    }
}

#[test]
fn both_ik_roots_close_the_chain_and_out_has_the_larger_cosine() {
    let mut m = Delta::default_delta();
    for p in box_grid(4) {
        for arm in 0..ARMS {
            let [out, inner] = m.arm_ik_roots(arm, &p).unwrap();
            assert!(out.cos() >= inner.cos());
            assert!(out > -std::f64::consts::PI && out <= std::f64::consts::PI);
            for (mode, t) in [(ElbowMode::Out, out), (ElbowMode::In, inner)] {
                m.working[arm] = mode;
                let theta = m.ik(&p).unwrap();
                assert_eq!(theta[arm], t);
                let e = m.closure_errors_m(&p, &theta).unwrap();
                assert!(e[arm].abs() < 1e-14, "{mode:?} {p}: {e:?}");
            }
            m.working[arm] = ElbowMode::Out;
        }
    }
}

#[test]
fn fk_returns_both_modes_and_the_default_is_below() {
    let m = Delta::default_delta();
    for case in reference()["cases"].as_array().unwrap() {
        let p = vec3(&case["p_m"]);
        let theta = vec3(&case["theta_rad"]);
        let [below, above] = m.fk_both(&theta).unwrap();
        assert!((below - p).norm() < 1e-12, "{below} vs {p}");
        assert!(above.z > below.z);
        // the other solution is a configuration too, and above the elbows
        assert!(m.closure_errors_m(&above, &theta).unwrap().iter().all(|e| e.abs() < 1e-12));
        assert!(m.elbows_b(&theta).unwrap().iter().all(|b| above.z > b.z));
        assert_eq!(m.fk(&theta, AssemblyMode::default()).unwrap(), below);
        assert_eq!(m.fk(&theta, AssemblyMode::Above).unwrap(), above);
        assert_eq!(m.assembly_mode_of(&above, &theta).unwrap(), AssemblyMode::Above);
        let near_above = above + Vector3::new(0.01, -0.02, 0.03);
        assert_eq!(m.fk_closest(&theta, &near_above).unwrap(), (above, AssemblyMode::Above));
        assert_eq!(m.fk_closest(&theta, &p).unwrap(), (below, AssemblyMode::Below));
    }
}

#[test]
fn ik_then_fk_round_trips_over_the_box_in_every_working_mode() {
    let mut m = Delta::default_delta();
    let mut worst = 0.0_f64;
    for mask in 0..8 {
        m.working = std::array::from_fn(|i| if mask >> i & 1 == 1 { ElbowMode::In } else { ElbowMode::Out });
        for p in box_grid(9) {
            let theta = m.ik(&p).unwrap();
            let both = m.fk_both(&theta).unwrap();
            let d = both.map(|s| (s - p).norm());
            let (near, other) = if d[0] <= d[1] { (0, 1) } else { (1, 0) };
            worst = worst.max(d[near]);
            assert!(d[near] < 1e-11, "{:?} {p}: {d:?}", m.working);
            assert!(m.closure_errors_m(&both[other], &theta).unwrap().iter().all(|e| e.abs() < 1e-11));
            if mask == 0 {
                assert_eq!(near, 0, "elbows out: the box is below, {p}");
                let (closest, mode) = m.fk_closest(&theta, &(p + Vector3::new(0.02, 0.0, 0.01))).unwrap();
                assert!((closest - p).norm() < 1e-11 && mode == AssemblyMode::Below);
            }
        }
    }
    println!("worst IK→FK error {worst:e} m");
}

#[test]
fn inverse_jacobian_matches_finite_differences_and_inverts_the_forward_one() {
    let m = Delta::default_delta();
    let ik = |p: &Vector3<f64>| m.ik(p).unwrap();
    for p in box_grid(5) {
        let j_plus = m.inverse_jacobian(&p).unwrap();
        let fd = central_difference(ik, &p, 1e-6);
        assert!((fd - j_plus).amax() < 1e-6 * j_plus.amax(), "{p}: {fd} vs {j_plus}");
        let theta = ik(&p);
        let j = m.forward_jacobian_at(&p, &theta).unwrap();
        assert!((j * j_plus - Matrix3::identity()).amax() < 1e-12);
        // and J is the derivative of the forward kinematics
        let fk = |t: &Vector3<f64>| m.fk(t, AssemblyMode::Below).unwrap();
        let fd_fk = central_difference(fk, &theta, 1e-7);
        assert!((fd_fk - j).amax() < 1e-6 * j.amax(), "{p}: {fd_fk} vs {j}");
    }
}

#[test]
fn direction_interaction_matches_finite_differences() {
    let m = Delta::default_delta();
    for p in box_grid(4) {
        let theta = m.ik(&p).unwrap();
        let m_dir = m.direction_interaction_b(&p, &theta).unwrap();
        for (i, mi) in m_dir.iter().enumerate() {
            let u_of = |q: &Vector3<f64>| m.forearm_directions_b(q, &m.ik(q).unwrap()).unwrap()[i];
            let fd = central_difference(u_of, &p, 1e-6);
            assert!((fd - mi).amax() < 1e-6 * mi.amax(), "arm {i} at {p}: {fd} vs {mi}");
        }
    }
}

#[test]
fn unreachable_points_and_bad_inputs_are_errors_not_nan() {
    let m = Delta::default_delta();
    let far = Vector3::new(0.0, 0.0, -1.2);
    let err = m.ik(&far).unwrap_err();
    assert!(matches!(err, DeltaError::Unreachable { arm: 1, z_m, .. } if z_m == -1.2), "{err}");
    let text = err.to_string();
    assert!(text.contains("arm 1") && text.contains("-1.200000") && text.contains("|G|"), "{text}");
    // too close to the base for arm 2 only
    assert!(matches!(m.ik(&Vector3::new(0.35, 0.0, -0.1)), Err(DeltaError::Unreachable { .. })));
    let nan = Vector3::new(f64::NAN, 0.0, -0.6);
    assert!(matches!(m.ik(&nan), Err(DeltaError::NotFinite { .. })));
    assert!(matches!(m.inverse_jacobian(&nan), Err(DeltaError::NotFinite { .. })));
    let bad_theta = Vector3::new(0.2, f64::INFINITY, 0.2);
    assert!(matches!(m.fk_both(&bad_theta), Err(DeltaError::NotFinite { .. })));
    assert!(m.segments_b(&start_position_m(), &bad_theta).is_err());
    assert!(matches!(m.arm_ik(3, &start_position_m(), ElbowMode::Out), Err(DeltaError::ArmIndex { index: 3 })));
    // spheres that do not meet: forearms shorter than the centres' circumradius
    let apart = DeltaGeometry { forearm_m: 0.3, ..DeltaGeometry::default_delta() };
    let short = Delta::new(apart).unwrap();
    let err = short.fk_both(&Vector3::zeros()).unwrap_err();
    assert!(matches!(err, DeltaError::NotAssemblable { residual_m2, .. } if residual_m2 < 0.0), "{err}");
}

#[test]
fn validate_names_the_bad_field() {
    let good = DeltaGeometry::default_delta();
    let cases = [
        (DeltaGeometry { forearm_m: -0.7, ..good }, "forearm_m"),
        (DeltaGeometry { upper_arm_m: f64::NAN, ..good }, "upper_arm_m"),
        (DeltaGeometry { base_radius_m: f64::INFINITY, ..good }, "base_radius_m"),
        (DeltaGeometry { forearm_radius_m: 0.0, ..good }, "forearm_radius_m"),
        (DeltaGeometry { arm_angles_rad: [0.0, 2.0, std::f64::consts::TAU], ..good }, "arm_angles_rad[2]"),
        (DeltaGeometry { arm_angles_rad: [0.0, f64::NAN, 1.0], ..good }, "arm_angles_rad[1]"),
    ];
    for (g, name) in cases {
        let err = g.validate().unwrap_err();
        assert!(matches!(err, DeltaError::InvalidGeometry { field, .. } if field == name), "{err}");
        assert!(err.to_string().contains(name));
        assert!(Delta::new(g).is_err());
    }
}

#[test]
fn points_follow_the_layout() {
    let m = Delta::default_delta();
    let g = &m.geometry;
    let theta = Vector3::new(0.3, -0.2, 1.1);
    let (a, b, db) = (g.joint_points_b(), m.elbows_b(&theta).unwrap(), m.elbow_derivatives_b(&theta).unwrap());
    for i in 0..ARMS {
        assert!((a[i].norm() - g.base_radius_m).abs() < 1e-15 && a[i].z == 0.0);
        assert!(((b[i] - a[i]).norm() - g.upper_arm_m).abs() < 1e-15);
        // θ below the horizontal, about the joint axis w_i
        assert!((b[i].z + g.upper_arm_m * theta[i].sin()).abs() < 1e-15);
        assert!((db[i] - g.joint_axes_b()[i].cross(&(b[i] - a[i]))).norm() < 1e-15);
        assert!((g.radial_axes_b()[i] * g.platform_radius_m - g.platform_offsets_b()[i]).norm() < 1e-16);
    }
    assert!((rz(std::f64::consts::FRAC_PI_2) * Vector3::x() - Vector3::y()).norm() < 1e-16);
    let p = start_position_m();
    let segs = m.segments_b(&p, &theta).unwrap();
    let c = m.attachments_b(&p).unwrap();
    for i in 0..ARMS {
        assert_eq!(segs[i], [(a[i], b[i]), (b[i], c[i])]);
    }
}

#[test]
fn type1_configuration_is_detected() {
    // Arm 1 folded: upper arm pointing up (θ_1 = −1.5), forearm back along
    // it through the joint, so u_1 ⊥ ∂B_1/∂θ_1; arms 2 and 3 reach the point.
    let m = Delta::default_delta();
    let g = &m.geometry;
    let t0: f64 = -1.5;
    let b0 = Vector3::new(g.base_radius_m + g.upper_arm_m * t0.cos(), 0.0, -g.upper_arm_m * t0.sin());
    let u0 = -Vector3::new(t0.cos(), 0.0, -t0.sin());
    let p = b0 + g.forearm_m * u0 - g.platform_offsets_b()[0];
    let theta = Vector3::new(t0, m.arm_ik(1, &p, ElbowMode::Out).unwrap(), m.arm_ik(2, &p, ElbowMode::Out).unwrap());
    assert!(m.closure_errors_m(&p, &theta).unwrap().iter().all(|e| e.abs() < 1e-14));
    let s = m.singularities(&p, &theta).unwrap();
    assert!(s.type1_m[0].abs() < 1e-15, "{s:?}");
    assert!(s.type1_min_normalised(g.upper_arm_m) < 1e-14);
    assert!(s.type1_m[1].abs() > 0.01 && s.type1_m[2].abs() > 0.01);
    let err = m.inverse_jacobian_at(&p, &theta).unwrap_err();
    assert!(matches!(err, DeltaError::Type1Singular { arm: 1, .. }), "{err}");
    assert!(matches!(m.direction_interaction_b(&p, &theta), Err(DeltaError::Type1Singular { arm: 1, .. })));
    // the two IK roots of arm 1 merge there
    let [out, inner] = m.arm_ik_roots(0, &p).unwrap();
    assert!(wrap_angle(out - inner).abs() < 1e-6 && wrap_angle(out - t0).abs() < 1e-6);
    // J is still defined and loses a column
    let j = m.forward_jacobian_at(&p, &theta).unwrap();
    assert!(j.column(0).norm() < 1e-14);
}

#[test]
fn type2_configuration_is_detected() {
    // θ = (s, 0, 0): arms 2 and 3 horizontal, arm 1 turned up and inwards;
    // the circumradius ρ of the sphere centres grows through l_b for s in
    // (−2.885, −2.82) (0.72 m and 0.65 m). Bisect to where the spheres just
    // meet (ρ = l_b): there the two assembly modes merge at the circumcentre
    // and the forearms lie in the centres' plane.
    let m = Delta::default_delta();
    let theta_of = |s: f64| Vector3::new(s, 0.0, 0.0);
    let (mut apart, mut meet) = (-2.885, -2.82);
    assert!(m.fk_both(&theta_of(apart)).is_err() && m.fk_both(&theta_of(meet)).is_ok());
    for _ in 0..80 {
        let mid = 0.5 * (apart + meet);
        if m.fk_both(&theta_of(mid)).is_ok() {
            meet = mid;
        } else {
            apart = mid;
        }
    }
    let theta = theta_of(meet);
    let [below, above] = m.fk_both(&theta).unwrap();
    assert!((below - above).norm() < 1e-6, "the assembly modes merge: {below} {above}");
    let p = 0.5 * (below + above);
    // FK_MERGE_TOL lets ρ exceed l_b by up to 1e-12 l_b / 2
    assert!(m.closure_errors_m(&p, &theta).unwrap().iter().all(|e| e.abs() < 1e-12));
    // a configuration of the robot in some working modes
    for i in 0..ARMS {
        let roots = m.arm_ik_roots(i, &p).unwrap();
        assert!(roots.iter().any(|r| wrap_angle(r - theta[i]).abs() < 1e-6), "arm {i}: {roots:?}");
    }
    let s = m.singularities(&p, &theta).unwrap();
    assert!(s.type2.abs() < 1e-12, "{s:?}");
    assert!(s.type1_min_normalised(m.geometry.upper_arm_m) > 0.3, "not a Type 1: {s:?}");
    let err = m.forward_jacobian_at(&p, &theta).unwrap_err();
    assert!(matches!(err, DeltaError::Type2Singular { .. }), "{err}");
    assert!(m.inverse_jacobian_at(&p, &theta).is_ok());
}

#[test]
fn parallel_forearms_are_a_type2_configuration_too() {
    // Elbows out, y = −0.1, z = −0.3: near x = 0.675 the sphere centres of
    // arms 2 and 3 both reach the z axis (θ = 2π/3), forearms 2 and 3 are
    // parallel and det[u] changes sign; the forward kinematics is then a
    // circle, reported as collinear centres. (Far outside the working box.)
    let m = Delta::default_delta();
    let det = |x: f64| {
        let p = Vector3::new(x, -0.1, -0.3);
        m.singularities(&p, &m.ik(&p).unwrap()).unwrap().type2
    };
    let (mut lo, mut hi) = (0.6, 0.7);
    assert!(det(lo) * det(hi) < 0.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if det(mid) * det(lo) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let p = Vector3::new(lo, -0.1, -0.3);
    let theta = m.ik(&p).unwrap();
    assert!(m.singularities(&p, &theta).unwrap().type2.abs() < 1e-12);
    let u = m.forearm_directions_b(&p, &theta).unwrap();
    assert!((u[1] - u[2]).norm() < 1e-9, "{u:?}");
    assert!(matches!(m.forward_jacobian_at(&p, &theta), Err(DeltaError::Type2Singular { .. })));
    assert!(matches!(m.fk_both(&theta), Err(DeltaError::CollinearCentres { .. })));
}
