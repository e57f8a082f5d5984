//! Geometry for a recording's viewing channels: the robot's cylinders as a
//! Foxglove scene entity (`/legs`: each posed at its centre with its axis
//! along the primitive's z, sized by its diameter and length), and image
//! lines clipped to the frame (`/camera/legs`).

use foxglove::messages::{Color, CylinderPrimitive, Pose, Quaternion, SceneEntity, Timestamp, Vector3 as FgVector3};
use nalgebra::{UnitQuaternion, Vector3};

/// The primitive of one cylinder (`None` for a degenerate one).
pub fn cylinder(c: &camera::Cylinder) -> Option<CylinderPrimitive> {
    let axis = c.p1 - c.p0;
    let length = axis.norm();
    if !(length > 0.0 && c.radius_m > 0.0 && length.is_finite()) {
        return None;
    }
    let z = Vector3::z();
    // `rotation_between` has no answer for opposite vectors: half a turn about x
    let turn = UnitQuaternion::rotation_between(&z, &axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let centre = (c.p0 + c.p1) / 2.0;
    let grey = 0.35 + 0.5 * c.albedo.clamp(0.0, 1.0);
    Some(CylinderPrimitive {
        pose: Some(Pose {
            position: Some(FgVector3 { x: centre.x, y: centre.y, z: centre.z }),
            orientation: Some(Quaternion { x: turn.i, y: turn.j, z: turn.k, w: turn.w }),
        }),
        size: Some(FgVector3 { x: 2.0 * c.radius_m, y: 2.0 * c.radius_m, z: length }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(Color { r: grey, g: grey, b: grey * 1.05, a: 0.7 }),
    })
}

/// The robot's cylinders (in the true camera's frame, `camera`) as one entity.
pub fn robot_entity(timestamp: Option<Timestamp>, cylinders: &[camera::Cylinder]) -> SceneEntity {
    SceneEntity {
        timestamp,
        frame_id: "camera".into(),
        id: "robot".into(),
        cylinders: cylinders.iter().filter_map(cylinder).collect(),
        ..Default::default()
    }
}

/// The two points where the pixel line `l` (`lᵀ (u, v, 1) = 0`) crosses the
/// image rectangle, if it does.
pub fn clip_image_line(l: &Vector3<f64>, width: f64, height: f64) -> Option<[[f64; 2]; 2]> {
    let (x0, y0, x1, y1) = (-0.5, -0.5, width - 0.5, height - 0.5);
    let mut hits: Vec<[f64; 2]> = Vec::with_capacity(4);
    if l.y.abs() > 1e-12 {
        for x in [x0, x1] {
            let y = -(l.x * x + l.z) / l.y;
            if (y0..=y1).contains(&y) {
                hits.push([x, y]);
            }
        }
    }
    if l.x.abs() > 1e-12 {
        for y in [y0, y1] {
            let x = -(l.y * y + l.z) / l.x;
            if (x0..=x1).contains(&x) {
                hits.push([x, y]);
            }
        }
    }
    let first = *hits.first()?;
    let far = hits.iter().copied().max_by(|a, b| {
        let d = |p: &[f64; 2]| (p[0] - first[0]).hypot(p[1] - first[1]);
        d(a).total_cmp(&d(b))
    })?;
    ((far[0] - first[0]).hypot(far[1] - first[1]) > 0.5).then_some([first, far])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_line_is_clipped_to_the_rectangle() {
        // v = 100 across a 640 × 480 image
        let [a, b] = clip_image_line(&Vector3::new(0.0, 1.0, -100.0), 640.0, 480.0).unwrap();
        assert_eq!((a, b), ([-0.5, 100.0], [639.5, 100.0]));
        // the diagonal u = v
        let [a, b] = clip_image_line(&Vector3::new(1.0, -1.0, 0.0), 640.0, 480.0).unwrap();
        assert!((a[0] - a[1]).abs() < 1e-12 && (b[0] - b[1]).abs() < 1e-12);
        assert!((b[1] - 479.5).abs() < 1e-12 || (a[1] - 479.5).abs() < 1e-12);
        // a line that misses the image
        assert!(clip_image_line(&Vector3::new(0.0, 1.0, 1000.0), 640.0, 480.0).is_none());
    }

    #[test]
    fn a_cylinder_is_posed_at_its_centre_with_z_along_its_axis() {
        let c = camera::Cylinder {
            p0: Vector3::new(0.1, 0.0, 1.0),
            p1: Vector3::new(0.1, 0.3, 1.4),
            radius_m: 0.01,
            albedo: 0.8,
        };
        let p = cylinder(&c).unwrap();
        let size = p.size.unwrap();
        assert!((size.z - 0.5).abs() < 1e-12 && (size.x - 0.02).abs() < 1e-15);
        let pose = p.pose.unwrap();
        let (o, at) = (pose.orientation.unwrap(), pose.position.unwrap());
        assert!((at.y - 0.15).abs() < 1e-12 && (at.z - 1.2).abs() < 1e-12);
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
        let z = q * Vector3::z();
        assert!((z - (c.p1 - c.p0).normalize()).norm() < 1e-12, "{z}");
        // pointing down −z: half a turn
        let down = camera::Cylinder { p1: Vector3::new(0.1, 0.0, 0.5), ..c };
        let o = cylinder(&down).unwrap().pose.unwrap().orientation.unwrap();
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
        assert!((q * Vector3::z() + Vector3::z()).norm() < 1e-12);
        assert!(cylinder(&camera::Cylinder { p1: c.p0, ..c }).is_none());
    }
}
