//! Conservative image silhouettes of the parts a robot's estimator predicts
//! near a leg, as capsules (a segment and a radius, in pixels), so that a
//! detector can leave out the edge samples whose profile would reach into
//! another part: where another part crosses or touches a leg, a profile
//! sees two overlapping limbs, and the points a fraction of a pixel off
//! would survive the robust fit and bias it.
//!
//! A capsule contains the part's image: a cylinder's projected axis
//! widened by its radius seen at its nearest end, a disc's (a short
//! cylinder along its normal) projected rim points' principal axis widened
//! to take them all in.

use kinematics::CameraModel;
use nalgebra::{Point3, Vector2, Vector3};

/// Rim points per face of a disc's silhouette.
const RIM_POINTS: usize = 48;

/// A capsule in the image: every point within `radius_px` of the segment
/// `a_px b_px`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Silhouette {
    pub a_px: Vector2<f64>,
    pub b_px: Vector2<f64>,
    pub radius_px: f64,
}

impl Silhouette {
    /// The silhouette of the cylinder of radius `radius_m` from `p0_b` to
    /// `p1_b` (base frame); `None` when an end is not in front of the camera
    /// by more than the radius.
    pub fn cylinder(camera: &CameraModel, p0_b: &Vector3<f64>, p1_b: &Vector3<f64>, radius_m: f64) -> Option<Self> {
        let to_c = |p: &Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(*p)).coords;
        let (c0, c1) = (to_c(p0_b), to_c(p1_b));
        let k = &camera.intrinsics;
        let (a_px, b_px) = (k.project(&c0).ok()?, k.project(&c1).ok()?);
        let nearest_m = c0.z.min(c1.z);
        (nearest_m > radius_m).then(|| Self {
            a_px,
            b_px,
            radius_px: radius_m * k.fx.max(k.fy) / (nearest_m - radius_m),
        })
    }

    /// The silhouette of a disc (a cylinder of radius `radius_m`, its faces
    /// `thickness_m` apart, centred on `centre_b` with axis `normal_b`): the
    /// segment along the principal axis of its projected rim points,
    /// between their extremes, widened to the farthest of them (plus the
    /// chord's sag between two of them). `None` when a rim point is not in
    /// front of the camera.
    pub fn disc(
        camera: &CameraModel,
        centre_b: &Vector3<f64>,
        normal_b: &Vector3<f64>,
        radius_m: f64,
        thickness_m: f64,
    ) -> Option<Self> {
        let n = normal_b.try_normalize(1e-12)?;
        let e1 = n.cross(&if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
        let e2 = n.cross(&e1);
        let k = &camera.intrinsics;
        let mut points = [Vector2::zeros(); 2 * RIM_POINTS];
        let mut nearest_m = f64::INFINITY;
        for (j, p) in points.iter_mut().enumerate() {
            let angle = std::f64::consts::TAU * (j % RIM_POINTS) as f64 / RIM_POINTS as f64;
            let face = if j < RIM_POINTS { -0.5 } else { 0.5 } * thickness_m;
            let rim_b = centre_b + n * face + (e1 * angle.cos() + e2 * angle.sin()) * radius_m;
            let rim_c = camera.c_from_b.transform_point(&Point3::from(rim_b)).coords;
            nearest_m = nearest_m.min(rim_c.z);
            *p = k.project(&rim_c).ok()?;
        }
        let mean = points.iter().sum::<Vector2<f64>>() / points.len() as f64;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &points {
            let d = p - mean;
            (sxx, sxy, syy) = (sxx + d.x * d.x, sxy + d.x * d.y, syy + d.y * d.y);
        }
        // the major axis of the 2×2 scatter
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let axis = Vector2::new(angle.cos(), angle.sin());
        let across = Vector2::new(-axis.y, axis.x);
        let (mut lo, mut hi, mut half_width) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for p in &points {
            let d = p - mean;
            (lo, hi) = (lo.min(d.dot(&axis)), hi.max(d.dot(&axis)));
            half_width = half_width.max(d.dot(&across).abs());
        }
        // a chord between neighbouring rim points lies inside the rim by at
        // most r (1 − cos(π / RIM_POINTS)), seen at the nearest rim point
        let sag_m = radius_m * (1.0 - (std::f64::consts::PI / RIM_POINTS as f64).cos());
        let sag_px = sag_m * k.fx.max(k.fy) / nearest_m;
        Some(Self { a_px: mean + axis * lo, b_px: mean + axis * hi, radius_px: half_width + sag_px })
    }

    /// Whether the segment `p q` comes within `clearance_px` of the capsule.
    pub fn near(&self, p: &Vector2<f64>, q: &Vector2<f64>, clearance_px: f64) -> bool {
        segment_distance(p, q, &self.a_px, &self.b_px) < self.radius_px + clearance_px
    }
}

/// Distance between the segments `p1 q1` and `p2 q2` (px).
pub fn segment_distance(p1: &Vector2<f64>, q1: &Vector2<f64>, p2: &Vector2<f64>, q2: &Vector2<f64>) -> f64 {
    let cross = |a: &Vector2<f64>, b: &Vector2<f64>| a.x * b.y - a.y * b.x;
    let (d1, d2) = (q1 - p1, q2 - p2);
    let side = |o: &Vector2<f64>, d: &Vector2<f64>, x: &Vector2<f64>| cross(d, &(x - o));
    let crosses = side(p1, &d1, p2) * side(p1, &d1, q2) < 0.0 && side(p2, &d2, p1) * side(p2, &d2, q1) < 0.0;
    if crosses {
        return 0.0;
    }
    let to_segment = |x: &Vector2<f64>, o: &Vector2<f64>, d: &Vector2<f64>| {
        let t = if d.norm_squared() > 0.0 { ((x - o).dot(d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
        (x - (o + d * t)).norm()
    };
    to_segment(p1, p2, &d2).min(to_segment(q1, p2, &d2)).min(to_segment(p2, p1, &d1)).min(to_segment(q2, p1, &d1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::Intrinsics;

    #[test]
    fn segment_distance_is_zero_when_crossing_and_euclidean_otherwise() {
        let v = |x: f64, y: f64| Vector2::new(x, y);
        assert_eq!(segment_distance(&v(0.0, 0.0), &v(2.0, 2.0), &v(0.0, 2.0), &v(2.0, 0.0)), 0.0);
        assert!(
            (segment_distance(&v(0.0, 0.0), &v(1.0, 0.0), &v(3.0, 4.0), &v(3.0, 9.0)) - 20f64.sqrt()).abs() < 1e-12
        );
        assert!((segment_distance(&v(0.0, 0.0), &v(4.0, 0.0), &v(2.0, 1.0), &v(2.0, 3.0)) - 1.0).abs() < 1e-12);
    }

    fn camera() -> CameraModel {
        // at (0, 0, 1) looking down −z
        CameraModel::from_axes(
            Intrinsics::centred(640, 480, 500.0, 500.0),
            &Vector3::new(0.0, 0.0, 1.0),
            &Vector3::x(),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap()
    }

    /// Every point of the disc (faces and rim, on a fine polar grid) projects
    /// inside its silhouette, and the silhouette is no more than a few pixels
    /// wider than the projected points, seen face-on, obliquely and edge-on.
    #[test]
    fn a_disc_lies_inside_its_silhouette_and_fills_it() {
        let cam = camera();
        let k = cam.intrinsics;
        for (centre, normal) in [
            (Vector3::new(0.05, -0.02, 0.0), Vector3::z()),
            (Vector3::new(0.1, 0.05, 0.2), Vector3::new(0.3, 0.2, 1.0)),
            (Vector3::new(-0.1, 0.0, 0.3), Vector3::x()),
        ] {
            let (r, t) = (0.07, 0.015);
            let s = Silhouette::disc(&cam, &centre, &normal, r, t).unwrap();
            let n = normal.normalize();
            let e1 = n.cross(&Vector3::new(0.0, 1.0, 0.0)).try_normalize(1e-9).unwrap_or(Vector3::z());
            let e2 = n.cross(&e1);
            let mut widest = 0.0f64;
            for i in 0..=20 {
                for j in 0..200 {
                    for face in [-0.5, 0.0, 0.5] {
                        let rho = r * f64::from(i) / 20.0;
                        let a = std::f64::consts::TAU * f64::from(j) / 200.0;
                        let p = centre + n * (face * t) + (e1 * a.cos() + e2 * a.sin()) * rho;
                        let px = cam.project_b(&p).unwrap();
                        let d = segment_distance(&px, &px, &s.a_px, &s.b_px);
                        assert!(d <= s.radius_px + 1e-9, "{p:?} at {d:.3} px outside {:.3} px", s.radius_px);
                        widest = widest.max(d);
                    }
                }
            }
            assert!(s.radius_px - widest < 1.0, "silhouette {:.2} px for a disc {widest:.2} px wide", s.radius_px);
            assert!(k.fx * r / 1.3 < (s.b_px - s.a_px).norm() / 2.0 + s.radius_px);
        }
    }

    #[test]
    fn a_cylinder_behind_the_camera_has_no_silhouette() {
        let cam = camera();
        let front = Silhouette::cylinder(&cam, &Vector3::zeros(), &Vector3::new(0.1, 0.0, 0.0), 0.01).unwrap();
        assert!((front.radius_px - 0.01 * 500.0 / 0.99).abs() < 1e-9);
        assert!(Silhouette::cylinder(&cam, &Vector3::zeros(), &Vector3::new(0.0, 0.0, 2.0), 0.01).is_none());
    }
}
