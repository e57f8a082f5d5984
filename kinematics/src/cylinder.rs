//! A cylindrical leg of radius `R` around the axis `(u, h)` and its two image
//! edges (thesis eqs. 3.6–3.13, with the eq. 3.13 sign erratum of
//! `docs/frames.md`). All quantities are in the camera frame.

use nalgebra::Vector3;

use crate::{GeometryError, Line};

/// Interpretation-plane normals `(n¹, n²)` of the two edges (limbs) of the
/// cylinder of radius `radius_m` around `axis_c` (thesis eqs. 3.6, 3.7):
/// `n¹ = −cos θ h̲ − sin θ (u × h̲)`, `n² = +cos θ h̲ − sin θ (u × h̲)`,
/// `cos θ = sqrt(|h|² − R²)/|h|`, `sin θ = R/|h|`.
/// Both normals point away from the leg: `n^jᵀ A = −R` for every axis point `A`
/// (eq. 3.9), and `n¹ × n²` is along `u`.
pub fn edges_of_cylinder(axis_c: &Line, radius_m: f64) -> Result<[Vector3<f64>; 2], GeometryError> {
    if !(radius_m > 0.0) || !radius_m.is_finite() {
        return Err(GeometryError::Invalid { what: "cylinder radius (m)", value: radius_m });
    }
    let dist = axis_c.h.norm();
    if !(dist > radius_m) {
        return Err(GeometryError::CameraInsideCylinder { distance_m: dist, radius_m });
    }
    let h_unit = axis_c.h / dist;
    let sin_t = radius_m / dist;
    let cos_t = ((dist - radius_m) * (dist + radius_m)).sqrt() / dist;
    let w = axis_c.u.cross(&h_unit);
    Ok([-cos_t * h_unit - sin_t * w, cos_t * h_unit - sin_t * w])
}

/// The axis `(u, h)` back from the two edge normals (eqs. 3.8, 3.12, 3.13
/// corrected): `u = n¹ × n² / |n¹ × n²|`,
/// `D = −(R / sin θ) (n¹ + n²)/|n¹ + n²|`, `h = D × u`.
/// The half-angle is `θ = atan2(|n¹ + n²|, |n¹ − n²|)` (same as
/// `n¹ · n² = −cos 2θ` for exact unit normals, and better conditioned for the
/// thin legs seen here). Swapping the edges flips `u` (and `h`).
pub fn axis_from_edges(n1: &Vector3<f64>, n2: &Vector3<f64>, radius_m: f64) -> Result<Line, GeometryError> {
    if !(radius_m > 0.0) || !radius_m.is_finite() {
        return Err(GeometryError::Invalid { what: "cylinder radius (m)", value: radius_m });
    }
    let (n1, n2) = match (n1.try_normalize(1e-300), n2.try_normalize(1e-300)) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(GeometryError::DegenerateEdges),
    };
    let cross = n1.cross(&n2);
    let sum = n1 + n2;
    let diff = n1 - n2;
    let (cross_n, sum_n, diff_n) = (cross.norm(), sum.norm(), diff.norm());
    if !(cross_n > 1e-14) || !(sum_n > 1e-14) {
        return Err(GeometryError::DegenerateEdges);
    }
    let u = cross / cross_n;
    let theta = sum_n.atan2(diff_n);
    let d = -(radius_m / theta.sin()) * (sum / sum_n);
    if !d.iter().all(|x| x.is_finite()) {
        return Err(GeometryError::NotFinite { what: "cylinder axis point" });
    }
    Ok(Line { u, h: d.cross(&u) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_axes() -> Vec<(Line, f64)> {
        // A deterministic spread of axes in front of the camera.
        let mut out = Vec::new();
        for i in 0..40 {
            let f = f64::from(i);
            let p = Vector3::new(0.4 * (f * 0.7).sin(), 0.3 * (f * 1.3).cos(), 0.5 + 0.05 * f);
            let d = Vector3::new((f * 0.9).cos(), (f * 0.4).sin(), 0.6 * (f * 2.1).sin());
            let r = 0.002 + 0.001 * f;
            out.push((Line::from_point_direction(&p, &d).unwrap(), r));
        }
        out
    }

    #[test]
    fn edges_point_away_from_every_axis_point() {
        for (axis, r) in random_axes() {
            let [n1, n2] = edges_of_cylinder(&axis, r).unwrap();
            for s in [-1.0, 0.0, 0.7, 3.0] {
                let a = axis.closest_point_to_origin() + s * axis.u;
                assert!((n1.dot(&a) + r).abs() < 1e-12);
                assert!((n2.dot(&a) + r).abs() < 1e-12);
            }
            assert!((n1.norm() - 1.0).abs() < 1e-14 && (n2.norm() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn edges_to_axis_round_trip_to_1e12() {
        for (axis, r) in random_axes() {
            let [n1, n2] = edges_of_cylinder(&axis, r).unwrap();
            let back = axis_from_edges(&n1, &n2, r).unwrap();
            assert!((back.u - axis.u).norm() < 1e-12, "u {} vs {}", back.u, axis.u);
            assert!((back.h - axis.h).norm() < 1e-12, "h {} vs {}", back.h, axis.h);
        }
    }

    #[test]
    fn swapped_edges_flip_direction() {
        let (axis, r) = random_axes()[3];
        let [n1, n2] = edges_of_cylinder(&axis, r).unwrap();
        let back = axis_from_edges(&n2, &n1, r).unwrap();
        assert!((back.u + axis.u).norm() < 1e-12 && (back.h + axis.h).norm() < 1e-12);
    }

    #[test]
    fn the_printed_plus_sign_of_eq_3_13_would_fail_the_round_trip() {
        // Erratum check: with h = D × u (our convention) the axis comes back;
        // with the printed sign, h = −D × u, it comes back mirrored.
        let (axis, r) = random_axes()[5];
        let [n1, n2] = edges_of_cylinder(&axis, r).unwrap();
        let back = axis_from_edges(&n1, &n2, r).unwrap();
        let printed = -back.h;
        assert!((printed - axis.h).norm() > 1e-3);
    }

    #[test]
    fn edges_match_reference_vectors() {
        // testdata/reference-vectors.json, "cylinder_edges" (computed independently, numpy, float64)
        let cases = [
            (
                [0.0750572799628002, 0.23832828058174532, 1.2205485521961548],
                [-0.6323984977372046, -0.32285622772920797, -0.7041562300201517],
                [0.2262413577607701, -0.7190210195299959, 0.12648573633578197],
                0.01,
                [-0.28661463297884576, 0.9420183384075415, -0.17450931856579083],
                [0.30534668482617006, -0.939302718286923, 0.15644106073683206],
            ),
            (
                [-0.29684081726065514, 0.19273705102965977, 1.237655543001637],
                [-0.7153653745955425, 0.5647545804432578, 0.4114664563462483],
                [-0.6196668055273618, -0.7632358819624496, -0.02976479850220229],
                0.006,
                [0.628165384856348, 0.7776875507428078, 0.02470470983292333],
                [-0.6318524087002988, -0.7742606629994933, -0.03581842195317505],
            ),
            (
                [-0.14707824740752523, -0.03295421647041208, 1.0036386071663626],
                [0.4397684526343243, -0.8501947872232488, -0.289434849052471],
                [0.8628264107385996, 0.39879902694032066, 0.13953738404477894],
                0.02,
                [-0.8978408466451695, -0.40827373226413766, -0.16490716672903083],
                [0.8979798580096598, 0.4217559708861952, 0.12551524063154196],
            ),
            (
                [0.07330753766469761, 0.29337608860913095, 0.7722469585884791],
                [-0.17846471749248888, -0.9621565782328235, 0.20592489789637095],
                [0.8034359323182679, -0.1529146825075639, -0.01817604882545934],
                0.01,
                [-0.9827816531640067, 0.1844857685928755, 0.010257845335054857],
                [0.9813179504200077, -0.18933329427710213, -0.03417577887415786],
            ),
        ];
        for (p, u, h, r, n1_ref, n2_ref) in cases {
            let axis = Line::from_point_direction(&Vector3::from(p), &Vector3::from(u)).unwrap();
            assert!((axis.h - Vector3::from(h)).norm() < 1e-12, "moment of the reference axis");
            let [n1, n2] = edges_of_cylinder(&axis, r).unwrap();
            assert!((n1 - Vector3::from(n1_ref)).norm() < 1e-12, "n1 {n1}");
            assert!((n2 - Vector3::from(n2_ref)).norm() < 1e-12, "n2 {n2}");
            let back = axis_from_edges(&Vector3::from(n1_ref), &Vector3::from(n2_ref), r).unwrap();
            assert!((back.u - axis.u).norm() < 1e-12 && (back.h - axis.h).norm() < 1e-12);
        }
    }

    #[test]
    fn camera_inside_cylinder_is_an_error() {
        let axis = Line::from_point_direction(&Vector3::new(0.005, 0.0, 0.0), &Vector3::z()).unwrap();
        assert!(matches!(edges_of_cylinder(&axis, 0.01), Err(GeometryError::CameraInsideCylinder { .. })));
        assert!(matches!(axis_from_edges(&Vector3::x(), &Vector3::x(), 0.01), Err(GeometryError::DegenerateEdges)));
    }
}
