use super::*;

/// testdata/reference-vectors.json: values computed independently of this project (numpy, float64).
fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("../../../../testdata/reference-vectors.json")).expect("reference vectors parse")
}

fn v2(v: &serde_json::Value) -> Vector2<f64> {
    Vector2::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

#[test]
fn matches_reference_vectors() {
    let r = reference();
    let fb = FiveBar::thesis();
    for case in r["fivebar"].as_array().unwrap() {
        let c = v2(&case["C"]);
        let q = fb.ik(&c).unwrap();
        assert!((q - v2(&case["q"])).norm() < 1e-12, "q at {c}: {q}");
        let [b1, b2] = fb.elbows(&q);
        assert!((b1 - v2(&case["B1"])).norm() < 1e-12);
        assert!((b2 - v2(&case["B2"])).norm() < 1e-12);
        let lines = fb.distal_lines_b(&q, &c).unwrap();
        for (i, key) in ["u1", "u2"].iter().enumerate() {
            let u = v2(&case[*key]);
            assert!((lines[i].u - Vector3::new(u.x, u.y, 0.0)).norm() < 1e-12, "{key}");
        }
        let j = fb.inverse_jacobian(&q, &c).unwrap();
        for row in 0..2 {
            for col in 0..2 {
                let expected = case["J_inv"][row][col].as_f64().unwrap();
                assert!(
                    (j[(row, col)] - expected).abs() < 1e-10,
                    "J_inv[{row}][{col}] = {} vs {expected}",
                    j[(row, col)]
                );
            }
        }
        let m = fb.direction_interaction_b(&q, &c).unwrap();
        for leg in 0..2 {
            for row in 0..3 {
                for col in 0..3 {
                    let expected = case["M_u_T_base"][3 * leg + row][col].as_f64().unwrap();
                    assert!((m[leg][(row, col)] - expected).abs() < 1e-10, "M_u leg {leg} [{row}][{col}]");
                }
            }
        }
        // the forward kinematics comes back to C in its assembly mode; the
        // thesis's points (y < 0.2) are all in the mode `Below`, while
        // (-0.2, 0.3) of the reference set lies above B1B2.
        let mode = fb.assembly_mode_of(&q, &c);
        let back = fb.fk_mode(&q, mode).unwrap();
        assert!((back - c).norm() < 1e-12, "fk at {c}: {back}");
        if c.y < 0.2 {
            assert_eq!(mode, AssemblyMode::Below);
        }
    }
}

#[test]
fn c0_is_the_thesis_start_configuration() {
    let fb = FiveBar::thesis();
    let q = fb.ik(&Vector2::new(0.0, 0.196)).unwrap();
    assert!((q[0].to_degrees() - 101.748).abs() < 1e-3);
    assert!((q[1].to_degrees() - 78.252).abs() < 1e-3);
}

fn grid() -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    for i in 0..9 {
        for j in 0..7 {
            let c = Vector2::new(-0.25 + 0.06 * f64::from(i), 0.02 + 0.05 * f64::from(j));
            if FiveBar::thesis().ik(&c).is_ok() {
                out.push(c);
            }
        }
    }
    assert!(out.len() > 30);
    out
}

#[test]
fn fk_of_ik_returns_the_point_in_its_assembly_mode() {
    let fb = FiveBar::thesis();
    for c in grid() {
        let q = fb.ik(&c).unwrap();
        let mode = fb.assembly_mode_of(&q, &c);
        assert!((fb.fk_mode(&q, mode).unwrap() - c).norm() < 1e-10, "at {c}");
        let [b1, b2] = fb.elbows(&q);
        assert!(((c - b1).norm() - 0.35).abs() < 1e-12 && ((c - b2).norm() - 0.35).abs() < 1e-12);
    }
}

#[test]
fn inverse_jacobian_matches_finite_differences_of_ik() {
    let fb = FiveBar::thesis();
    let eps = 1e-7;
    for c in grid() {
        let q = fb.ik(&c).unwrap();
        let Ok(j) = fb.inverse_jacobian(&q, &c) else {
            continue;
        };
        for k in 0..2 {
            let mut dc = Vector2::zeros();
            dc[k] = eps;
            let fd = (fb.ik(&(c + dc)).unwrap() - fb.ik(&(c - dc)).unwrap()) / (2.0 * eps);
            let col = j.column(k);
            assert!((fd - col).norm() < 1e-6 * (1.0 + col.norm()), "at {c}, col {k}: fd {fd} vs {col}");
        }
    }
}

#[test]
fn direction_interaction_matches_finite_differences() {
    let fb = FiveBar::thesis();
    let eps = 1e-7;
    for c in grid() {
        let q = fb.ik(&c).unwrap();
        let Ok(m) = fb.direction_interaction_b(&q, &c) else {
            continue;
        };
        for k in 0..2 {
            let mut dc = Vector2::zeros();
            dc[k] = eps;
            let (cp, cm) = (c + dc, c - dc);
            let lp = fb.distal_lines_b(&fb.ik(&cp).unwrap(), &cp).unwrap();
            let lm = fb.distal_lines_b(&fb.ik(&cm).unwrap(), &cm).unwrap();
            for leg in 0..2 {
                let fd = (lp[leg].u - lm[leg].u) / (2.0 * eps);
                let col = m[leg].column(k);
                assert!((fd - col).norm() < 1e-6 * (1.0 + col.norm()), "leg {leg} at {c}");
            }
        }
        // rank 1 in the plane: the in-plane block annihilates v_i⊥
        for (leg, mi) in m.iter().enumerate() {
            let v_perp = Vector3::new(-q[leg].sin(), q[leg].cos(), 0.0);
            assert!((mi * v_perp).norm() < 1e-9);
        }
    }
}

#[test]
fn singularity_conditions_vanish_where_the_thesis_says() {
    let fb = FiveBar::thesis();
    // Type 2: B1, B2, C aligned ⇔ det A = 0; construct it: C on segment B1B2.
    let q = Vector2::new(2.0, 1.0);
    let [b1, b2] = fb.elbows(&q);
    let c = (b1 + b2) / 2.0;
    let s = fb.singularities(&q, &c);
    assert!(s.type2.abs() < 1e-15);
    // hidden Type 2: proximal links parallel
    let s = fb.singularities(&Vector2::new(1.3, 1.3), &Vector2::new(0.0, 0.5));
    assert!(s.hidden_type2.abs() < 1e-15);
    // Type 1: leg 1 stretched: C on the ray A1 B1 at distance l1 + l2
    let q1 = 1.2f64;
    let c = fb.geometry.base_m[0] + 0.65 * Vector2::new(q1.cos(), q1.sin());
    let s = fb.singularities(&Vector2::new(q1, 0.0), &c);
    assert!(s.type1[0].abs() < 1e-15);
    assert!(matches!(fb.inverse_jacobian(&Vector2::new(q1, 0.0), &c), Err(GeometryError::Singular { .. })));
}

#[test]
fn targets_of_the_thesis_lie_near_the_hidden_singularity() {
    // the thesis experiment: q1 − q2 within 0.4° at C_d1..C_d4 (near side), −0.12° at C_d5.
    let fb = FiveBar::thesis();
    let targets = [(-0.172, 0.030), (-0.050, 0.080), (0.036, 0.082), (0.092, 0.070)];
    for (x, y) in targets {
        let q = fb.ik(&Vector2::new(x, y)).unwrap();
        let d = (q[0] - q[1]).to_degrees();
        assert!(d > 0.15 && d < 0.45, "q1 − q2 = {d}° at ({x}, {y})");
    }
    let q = fb.ik(&Vector2::new(0.193, 0.013)).unwrap();
    assert!(((q[0] - q[1]).to_degrees() + 0.12).abs() < 0.01);
}

#[test]
fn unreachable_points_are_errors_not_nan() {
    let fb = FiveBar::thesis();
    assert!(matches!(fb.ik(&Vector2::new(0.0, 2.0)), Err(GeometryError::Unreachable { leg: 1, .. })));
    assert!(matches!(fb.fk(&Vector2::new(std::f64::consts::PI, 0.0)), Err(GeometryError::NotAssemblable { .. })));
}
